#!/usr/bin/env python3
"""Writes tests/fuzz/corpus/scene/*.toml and corpus/request/*.textproto: malformed (and a few
valid) scene files and SubmitRun requests, replayed by test_fuzz_corpus against parse_scene and
a real grancyld. Deterministic; run again after editing. Files found by the fuzzers are kept
beside these under names starting with "found-" (this script leaves those alone)."""
import os
import pathlib
import shutil

HERE = pathlib.Path(__file__).resolve().parent
SCENE = HERE / "corpus" / "scene"
REQUEST = HERE / "corpus" / "request"

BASE = """name = "corpus"
dt = 0.005
revolutions = 0.05
threads = 1
[drum]
diameter = 10.0
length = 8.0
omega = 0.5
[fill]
n = 200
seed = 7
[output]
sample_interval = 0.05
checkpoint_interval = 0.1
"""


def sub(old, new, text=BASE):
    assert old in text, old
    return text.replace(old, new, 1)


scenes = {
    # ---- TOML syntax
    "syntax-unterminated-string": 'name = "open\n',
    "syntax-unterminated-multiline": 'name = """never closed\n\n',
    "syntax-bad-table-header": "[drum\ndiameter = 10\n",
    "syntax-empty-table-name": "[]\n",
    "syntax-duplicate-key": sub("dt = 0.005\n", "dt = 0.005\ndt = 0.004\n"),
    "syntax-duplicate-table": BASE + "[drum]\nperiodic = true\n",
    "syntax-bad-escape": 'name = "a\\qb"\n',
    "syntax-key-without-value": "revolutions =\n",
    "syntax-value-without-key": "= 5\n",
    "syntax-unclosed-array": "[fill]\nn = 1\n[[particles]]\nr = [1, 2, 3\n",
    "syntax-nul-bytes": "name = \"a\x00b\"\nrevolutions = 1\x00\n",
    "syntax-bom-and-crlf": "\ufeff" + BASE.replace("\n", "\r\n"),
    "syntax-lone-cr": BASE.replace("\n", "\r"),
    "syntax-invalid-utf8": None,  # bytes, below
    "syntax-deep-arrays": "x = " + "[" * 5000 + "]" * 5000 + "\n",
    "syntax-deep-inline-tables": "x = " + "{a = " * 3000 + "1" + "}" * 3000 + "\n",
    "syntax-huge-integer": sub("n = 200", "n = 99999999999999999999999999999"),
    "syntax-bad-float": sub("dt = 0.005", "dt = 0.00.5"),
    "syntax-leading-zero": sub("n = 200", "n = 0200"),
    "syntax-date-for-number": sub("dt = 0.005", "dt = 1979-05-27T07:32:00Z"),
    "syntax-only-comment": "# nothing at all\n",
    "syntax-empty": "",
    "syntax-dotted-key-conflict": "drum = 5\ndrum.diameter = 10\n",
    "syntax-array-of-tables-vs-table": "[drum]\ndiameter = 10\n[[drum]]\n",
    # ---- schema: unknown keys and wrong types
    "schema-unknown-top-key": BASE + "colour = \"red\"\n",
    "schema-unknown-table": BASE + "[physics]\ng = 9.81\n",
    "schema-unknown-drum-key": sub("omega = 0.5\n", "omega = 0.5\nradius = 5\n"),
    "schema-string-for-float": sub("dt = 0.005", 'dt = "0.005"'),
    "schema-float-for-int": sub("n = 200", "n = 200.0"),
    "schema-bool-for-float": sub("diameter = 10.0", "diameter = true"),
    "schema-array-for-float": sub("diameter = 10.0", "diameter = [10.0]"),
    "schema-table-for-float": "revolutions = { value = 1 }\n",
    "schema-drum-not-a-table": "drum = 10\n",
    "schema-particles-not-array": BASE + "particles = 5\n",
    "schema-name-empty": sub('name = "corpus"', 'name = ""'),
    "schema-name-control-chars": sub('name = "corpus"', 'name = "a\\u0007b\\nc"'),
    "schema-name-huge": sub('name = "corpus"', 'name = "' + "n" * 60000 + '"'),
    "schema-seed-bad-string": sub("seed = 7", 'seed = "lots"'),
    "schema-seed-too-big-string": sub("seed = 7", 'seed = "18446744073709551616"'),
    "schema-seed-negative": sub("seed = 7", "seed = -1"),
    "schema-initial-unknown": sub("seed = 7\n", 'seed = 7\ninitial = "random"\n'),
    # ---- schema: values out of range
    "range-nan-dt": sub("dt = 0.005", "dt = nan"),
    "range-inf-revolutions": sub("revolutions = 0.05", "revolutions = inf"),
    "range-neg-inf-gravity": BASE + "gravity = -inf\n",
    "range-zero-dt": sub("dt = 0.005", "dt = 0.0"),
    "range-negative-dt": sub("dt = 0.005", "dt = -0.005"),
    "range-huge-dt": sub("dt = 0.005", "dt = 1e300"),
    "range-zero-revolutions": sub("revolutions = 0.05", "revolutions = 0"),
    "range-negative-revolutions": sub("revolutions = 0.05", "revolutions = -3"),
    "range-huge-revolutions": sub("revolutions = 0.05", "revolutions = 1e308"),
    "range-subnormal-revolutions": sub("revolutions = 0.05", "revolutions = 5e-324"),
    "range-omega-zero": sub("omega = 0.5", "omega = 0.0"),
    "range-omega-nan": sub("omega = 0.5", "omega = nan"),
    "range-omega-huge": sub("omega = 0.5", "omega = 1e300"),
    "range-diameter-tiny": sub("diameter = 10.0", "diameter = 0.5"),
    "range-diameter-negative": sub("diameter = 10.0", "diameter = -10"),
    "range-length-tiny": sub("length = 8.0", "length = 1.0"),
    "range-n-zero": sub("n = 200", "n = 0"),
    "range-n-negative": sub("n = 200", "n = -5"),
    "range-n-too-many-to-fit": sub("n = 200", "n = 50000"),
    "range-n-over-limit": sub("n = 200", "n = 50000001"),
    "range-n-int64-max": sub("n = 200", "n = 9223372036854775807"),
    "range-n-and-rho": sub("n = 200", "n = 200\nrho = 0.3"),
    "range-neither-n-nor-rho": sub("n = 200\n", ""),
    "range-rho-too-high": sub("n = 200", "rho = 0.9"),
    "range-rho-zero": sub("n = 200", "rho = 0.0"),
    "range-b-zero": sub("seed = 7", "seed = 7\nb = 0"),
    "range-b-huge": sub("seed = 7", "seed = 7\nb = 400"),
    "range-big-fraction-above-one": sub("seed = 7", "seed = 7\nbig_fraction = 1.5"),
    "range-blocks-zero": sub("seed = 7", 'seed = 7\ninitial = "presegregated"\nblocks = 0'),
    "range-blocks-huge": sub("seed = 7", 'seed = 7\ninitial = "presegregated"\nblocks = 2147483647'),
    "range-blocks-int-overflow": sub("seed = 7", 'seed = 7\ninitial = "presegregated"\nblocks = 4294967297'),
    "range-initial-speed-negative": sub("seed = 7", "seed = 7\ninitial_speed = -1"),
    "range-threads-negative": sub("threads = 1", "threads = -1"),
    "range-threads-huge": sub("threads = 1", "threads = 100000"),
    "range-sample-interval-zero": sub("sample_interval = 0.05", "sample_interval = 0"),
    "range-sample-interval-tiny": sub("sample_interval = 0.05", "sample_interval = 1e-300"),
    "range-checkpoint-interval-negative": sub("checkpoint_interval = 0.1", "checkpoint_interval = -1"),
    "range-checkpoints-kept-zero": BASE + "checkpoints_kept = 0\n",
    "range-checkpoints-kept-huge": BASE + "checkpoints_kept = 99999999999\n",
    "range-snapshot-every-negative": BASE + "snapshot_every = -2\n",
    "range-axial-bin-zero": BASE + "axial_bin = 0\n",
    "range-radial-bin-tiny": BASE + "radial_bin = 1e-300\n",
    "range-skin-negative": BASE + "[neighbour]\nskin = -0.4\n",
    "range-skin-huge": BASE + "[neighbour]\nskin = 1e300\n",
    "range-k-n-zero": BASE + "[forces]\nk_n = 0\n",
    "range-gamma-n-negative": BASE + "[forces]\ngamma_n = -1\n",
    "range-mu-too-big": BASE + "[forces]\nmu_bb = 11\n",
    "range-u-reset-zero": BASE + "[forces]\nu_reset = 0\n",
    "range-forces-nan": BASE + "[forces]\nk_g = nan\n",
    # ---- particle lists and files
    "particles-list-with-n": BASE + "[[particles]]\nr = [0, 0, 4]\n",
    "particles-missing-r": sub("n = 200\n", "") + "[[particles]]\ndiameter = 1.0\n",
    "particles-r-too-short": sub("n = 200\n", "") + "[[particles]]\nr = [0, 0]\n",
    "particles-r-strings": sub("n = 200\n", "") + '[[particles]]\nr = ["0", "0", "4"]\n',
    "particles-r-nan": sub("n = 200\n", "") + "[[particles]]\nr = [nan, 0, 4]\n",
    "particles-outside-drum": sub("n = 200\n", "") + "[[particles]]\nr = [100, 0, 4]\n",
    "particles-outside-caps": sub("n = 200\n", "") + "[[particles]]\nr = [0, 0, -4]\n",
    "particles-diameter-zero": sub("n = 200\n", "") + "[[particles]]\nr = [0, 0, 4]\ndiameter = 0\n",
    "particles-diameter-huge": sub("n = 200\n", "") + "[[particles]]\nr = [0, 0, 4]\ndiameter = 1e300\n",
    "particles-species-unknown": sub("n = 200\n", "") + '[[particles]]\nr = [0, 0, 4]\nspecies = "medium"\n',
    "particles-too-dense": sub("n = 200\n", "") + "".join(
        "[[particles]]\nr = [0, 0, 4]\n" for _ in range(400)),
    "particles-with-mixed-initial": sub("n = 200\n", 'initial = "mixed"\n') + "[[particles]]\nr = [0, 0, 4]\n",
    "file-absolute-path": sub("n = 200\n", 'from_file = "/etc/passwd"\n'),
    "file-traversal": sub("n = 200\n", 'from_file = "../../registry.sqlite3"\n'),
    "file-missing": sub("n = 200\n", 'initial = "file"\nfrom_file = "no/such/file.h5"\n'),
    "file-with-n": sub("n = 200\n", 'n = 200\ninitial = "file"\nfrom_file = "x/y.h5"\n'),
    "file-empty-name": sub("n = 200\n", 'initial = "file"\nfrom_file = ""\n'),
    # ---- valid ones (the parser and the daemon accept them)
    "valid-base": BASE,
    "valid-periodic": sub("omega = 0.5\n", "omega = -0.5\nperiodic = true\n"),
    "valid-presegregated": sub("seed = 7", 'seed = "18446744073709551615"\ninitial = "presegregated"\nblocks = 2'),
    "valid-particle-list": sub("n = 200\n", "") + '[[particles]]\nr = [0.5, -1.0, 4.0]\nv = [0, 1, 0]\nspecies = "big"\ndiameter = 2.0\n',
}

# SubmitRun requests (text format), replayed through a real grancyld.
requests = {
    "no-scene": "",
    "bad-run-id": 'run_id: "../etc" scene_toml: "revolutions = 0.05\\n[fill]\\nn = 100\\n"',
    "run-id-too-long": 'run_id: "' + "a" * 65 + '" scene { fill { n: 100 } }',
    "structured-nan": "scene { dt: nan fill { n: 100 } }",
    "structured-inf-revolutions": "scene { revolutions: inf fill { n: 100 } }",
    "structured-negative-n": "scene { fill { n: -1 } }",
    "structured-huge-n": "scene { fill { n: 9223372036854775807 } }",
    "structured-n-and-rho": "scene { fill { n: 100 rho: 0.3 } }",
    "structured-omega-zero": "scene { drum { omega: 0 } fill { n: 100 } }",
    "structured-drum-tiny": "scene { drum { diameter: 0.1 length: 0.1 } fill { n: 100 } }",
    "structured-mu-negative": "scene { force { mu { big_big: -1 } } fill { n: 100 } }",
    "structured-mu-from-gamma-nan": "scene { force { mu_from_gamma_max: nan } fill { n: 100 } }",
    "structured-blocks-negative": "scene { fill { n: 100 initial: INITIAL_STATE_PRESEGREGATED blocks: -3 } }",
    "structured-threads-negative": "scene { threads: -7 fill { n: 100 } }",
    "structured-checkpoints-kept-negative": "scene { output { checkpoints_kept: -1 } fill { n: 100 } }",
    "structured-sample-interval-zero": "scene { output { sample_interval: 0 } fill { n: 100 } }",
    "structured-particles-nan": "scene { fill { particles { r { x: nan y: 0 z: 1 } diameter: 1 } } }",
    "structured-particles-huge-diameter": "scene { fill { particles { r { x: 0 y: 0 z: 4 } diameter: 1e308 } } }",
    "structured-particles-zero-diameter": "scene { fill { particles { r { x: 0 y: 0 z: 4 } diameter: 0 } } }",
    "structured-particles-bad-species": "scene { fill { particles { r { x: 0 y: 0 z: 4 } diameter: 1 species: 7 } } }",
    "structured-initial-unknown-enum": "scene { fill { n: 100 initial: 99 } }",
    "structured-from-file-absolute": 'scene { fill { from_file: "/etc/passwd" } }',
    "structured-from-file-traversal": 'scene { fill { from_file: "x/../../registry.sqlite3" } }',
    "structured-from-file-no-artifact": 'scene { fill { from_file: "run/checkpoints/x.h5" } }',
    "structured-name-control": 'scene { name: "a\\001b" fill { n: 100 } }',
    "toml-and-structured-conflict": 'scene_toml: "[fill]\\nrho = 0.3\\n" scene { fill { particles { r { x: 0 y: 0 z: 4 } diameter: 1 } } }',
    "toml-syntax-error": 'scene_toml: "[drum\\n"',
    "toml-nul": 'scene_toml: "name = \\"a\\000b\\"\\n"',
    "toml-deep-arrays": 'scene_toml: "x = ' + "[" * 3000 + "]" * 3000 + '\\n"',
    "validate-only-valid": 'validate_only: true scene_toml: "revolutions = 0.05\\n[drum]\\ndiameter = 10.0\\nlength = 8.0\\nomega = 0.5\\n[fill]\\nn = 100\\n"',
    "valid-structured": 'run_id: "corpus-valid" scene { revolutions: 0.05 drum { diameter: 10 length: 8 omega: 0.5 } fill { n: 100 } }',
}


def main():
    for d in (SCENE, REQUEST):
        d.mkdir(parents=True, exist_ok=True)
        for f in d.iterdir():
            if not f.name.startswith("found-"):
                f.unlink()
    for name, text in scenes.items():
        path = SCENE / (name + ".toml")
        if text is None:
            path.write_bytes(b'name = "\xff\xfe\xc3\x28"\nrevolutions = 1\n')
        else:
            path.write_bytes(text.encode("utf-8", "surrogatepass"))
    for name, text in requests.items():
        (REQUEST / (name + ".textproto")).write_text(text + "\n")
    print(f"{len(scenes)} scenes, {len(requests)} requests")


if __name__ == "__main__":
    main()
