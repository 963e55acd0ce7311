#!/usr/bin/python3
"""grancyld as a generic gRPC client sees it: another language's gRPC and protobuf (Python's
grpcio and protobuf packages), no grancyl .proto files and no generated grancyl code.

The client asks server reflection (v1, the version current tools ask first) for the
descriptors of every service the daemon lists, builds its message classes from those alone,
and then drives a run: health, a scene that does not validate (INVALID_ARGUMENT naming the
field), an unknown run (NOT_FOUND), SubmitRun with start, WatchEvents (a server stream) to the
end, GetRun, the RunInfo as proto3 JSON. Only the reflection protocol itself is compiled, from
proto/grpc/reflection/v1/reflection.proto, as any client of the standard protocol does.

    generic_client.py GRANCYLD PROTOC PROTO_DIR
"""
import importlib.util
import json
import os
import signal
import subprocess
import sys
import tempfile
import time

import grpc
from google.protobuf import descriptor_pb2, descriptor_pool, json_format

try:  # protobuf >= 4.22
    from google.protobuf.message_factory import GetMessageClass
except ImportError:  # Debian 12's 4.21
    from google.protobuf import message_factory

    def GetMessageClass(descriptor):
        return message_factory.MessageFactory(descriptor.file.pool).GetPrototype(descriptor)


FAILURES = []


def check(ok, what):
    print(("ok    " if ok else "FAIL  ") + what, flush=True)
    if not ok:
        FAILURES.append(what)


def reflection_module(protoc, proto_dir, out_dir):
    os.makedirs(out_dir, exist_ok=True)
    subprocess.run([protoc, f"--proto_path={proto_dir}", f"--python_out={out_dir}",
                    os.path.join(proto_dir, "grpc/reflection/v1/reflection.proto")], check=True)
    # By path: the name grpc.reflection.v1 would be looked for inside the grpcio package.
    path = os.path.join(out_dir, "grpc", "reflection", "v1", "reflection_pb2.py")
    spec = importlib.util.spec_from_file_location("reflection_pb2", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


class Reflected:
    """Message classes and method paths built from reflection answers alone."""

    def __init__(self, channel, refl):
        self.pool = descriptor_pool.DescriptorPool()
        info = channel.stream_stream(
            "/grpc.reflection.v1.ServerReflection/ServerReflectionInfo",
            request_serializer=refl.ServerReflectionRequest.SerializeToString,
            response_deserializer=refl.ServerReflectionResponse.FromString)
        listed = list(info(iter([refl.ServerReflectionRequest(list_services="")]), timeout=10))
        self.services = [s.name for s in listed[0].list_services_response.service]
        asks = [refl.ServerReflectionRequest(file_containing_symbol=s) for s in self.services]
        files = {}
        for answer in info(iter(asks), timeout=10):
            symbol = answer.original_request.file_containing_symbol
            check(answer.WhichOneof("message_response") == "file_descriptor_response",
                  f"reflection describes {symbol}")
            protos = [descriptor_pb2.FileDescriptorProto.FromString(raw)
                      for raw in answer.file_descriptor_response.file_descriptor_proto]
            # The defining file first, as grpcurl expects, then the files it imports.
            check(bool(protos) and symbol.startswith(protos[0].package + "."),
                  f"the first file of {symbol}'s answer defines it")
            files.update((fd.name, fd) for fd in protos)
        added = set()

        def add(name):  # imports before the files that use them
            if name in added:
                return
            for dep in files[name].dependency:
                add(dep)
            self.pool.Add(files[name])
            added.add(name)

        for name in files:
            add(name)

    def message(self, name):
        return GetMessageClass(self.pool.FindMessageTypeByName(name))

    def method(self, channel, service, name):
        m = self.pool.FindServiceByName(service).FindMethodByName(name)
        request, response = GetMessageClass(m.input_type), GetMessageClass(m.output_type)
        kind = channel.unary_stream if m.server_streaming else channel.unary_unary
        call = kind(f"/{service}/{name}", request_serializer=request.SerializeToString,
                    response_deserializer=response.FromString)
        return call, request


def start_daemon(grancyld, data_dir):
    port_file = os.path.join(data_dir, "port")
    log = open(os.path.join(data_dir, "grancyld.log"), "w")
    proc = subprocess.Popen([grancyld, "--listen", "127.0.0.1:0", "--port-file", port_file,
                             "--data-dir", data_dir, "--max-concurrent-runs", "1",
                             "--threads-per-run", "1"], stdout=log, stderr=subprocess.STDOUT)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            sys.exit(f"grancyld exited with {proc.returncode}; see {log.name}")
        if os.path.exists(port_file) and open(port_file).read().strip():
            return proc, int(open(port_file).read())
        time.sleep(0.05)
    proc.kill()
    sys.exit("grancyld wrote no port file in 60 s")


TINY_SCENE = """name = "generic"
dt = 0.005
revolutions = 0.3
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


def main():
    grancyld, protoc, proto_dir = sys.argv[1:4]
    with tempfile.TemporaryDirectory() as tmp:
        refl = reflection_module(protoc, proto_dir, os.path.join(tmp, "py"))
        data_dir = os.path.join(tmp, "data")
        os.mkdir(data_dir)
        proc, port = start_daemon(grancyld, data_dir)
        try:
            with grpc.insecure_channel(f"127.0.0.1:{port}") as channel:
                grpc.channel_ready_future(channel).result(timeout=30)
                drive(channel, refl)
        finally:
            proc.send_signal(signal.SIGTERM)
            try:
                check(proc.wait(timeout=60) == 0, "grancyld stops on SIGTERM with status 0")
            except subprocess.TimeoutExpired:
                proc.kill()
                check(False, "grancyld stops on SIGTERM within 60 s")
    if FAILURES:
        sys.exit(f"{len(FAILURES)} check(s) failed")
    print("ok")


def drive(channel, refl):
    r = Reflected(channel, refl)
    for name in ("grancyl.v1.Grancyl", "grpc.health.v1.Health"):
        check(name in r.services, f"reflection lists {name}")
    g = "grancyl.v1.Grancyl"

    check_health, HealthRequest = r.method(channel, "grpc.health.v1.Health", "Check")
    health = check_health(HealthRequest(service=g), timeout=10)
    check(health.DESCRIPTOR.fields_by_name["status"].enum_type.values_by_number[
        health.status].name == "SERVING", "health of grancyl.v1.Grancyl is SERVING")

    submit, SubmitRunRequest = r.method(channel, g, "SubmitRun")
    bad = TINY_SCENE.replace("diameter = 10.0", "diameter = -10.0")
    try:
        submit(SubmitRunRequest(scene_toml=bad), timeout=10)
        check(False, "an invalid scene is refused")
    except grpc.RpcError as e:
        check(e.code() == grpc.StatusCode.INVALID_ARGUMENT, f"invalid scene: {e.code()}")
        check("drum.diameter" in e.details(), f"the refusal names the field: {e.details()!r}")

    get_run, GetRunRequest = r.method(channel, g, "GetRun")
    try:
        get_run(GetRunRequest(run_id="no-such-run"), timeout=10)
        check(False, "an unknown run is NOT_FOUND")
    except grpc.RpcError as e:
        check(e.code() == grpc.StatusCode.NOT_FOUND, f"unknown run: {e.code()}")

    answer = submit(SubmitRunRequest(scene_toml=TINY_SCENE, start=True), timeout=30)
    run_id = answer.run.run_id
    check(bool(run_id), f"SubmitRun gives a run id ({run_id})")

    watch, WatchEventsRequest = r.method(channel, g, "WatchEvents")
    kinds = [json_format.MessageToDict(e)["kind"]
             for e in watch(WatchEventsRequest(run_id=run_id, stop_when_idle=True), timeout=120)]
    check(len(kinds) >= 2, f"WatchEvents streams the run's events ({len(kinds)})")

    deadline = time.monotonic() + 120
    while True:
        info = get_run(GetRunRequest(run_id=run_id, include_scene=True), timeout=10)
        as_json = json.loads(json_format.MessageToJson(info, preserving_proto_field_name=True))
        if as_json.get("state") not in ("RUN_STATE_QUEUED", "RUN_STATE_RUNNING",
                                        "RUN_STATE_SUBMITTED") or time.monotonic() > deadline:
            break
        time.sleep(0.2)
    check(as_json.get("state") == "RUN_STATE_FINISHED", f"the run finishes ({as_json.get('state')})")
    check(abs(info.revolutions_done - 0.3) < 0.01, f"revolutions done {info.revolutions_done}")
    check(as_json.get("particle_count") == "200", "RunInfo JSON: int64 as a string, 200 grains")
    check("created_at" in as_json and as_json["created_at"].endswith("Z"),
          "RunInfo JSON: created_at as an RFC 3339 timestamp")
    check("[drum]" in info.scene_toml, "GetRun include_scene gives the canonical scene")


if __name__ == "__main__":
    main()
