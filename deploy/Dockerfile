# grancyld in a container. Build from the repository root:
#   docker build -f deploy/Dockerfile -t grancyl .
# Run (the 150 s stop timeout lets running runs write their checkpoints on SIGTERM):
#   docker run -d --name grancyld --stop-timeout 150 -p 127.0.0.1:50051:50051 \
#     -v grancyl-data:/var/lib/grancyl grancyl
# grancyld serves plaintext gRPC without authentication (see docs/deploy.md): publish the port
# on 127.0.0.1 only and reach it through an SSH tunnel, never on a public address.
# The install and build steps live in deploy/install-deps.sh and deploy/build.sh, which CI
# runs too (deploy/ci-deploy-check.sh), so the image is built the way CI tests it.

# ---- stage 1: build --------------------------------------------------------------------
FROM debian:12 AS build
# Build with the tests (GRANCYL_TESTS=1) to run the unit tests while building the image.
ARG GRANCYL_TESTS=0
ARG JOBS=
WORKDIR /src
# The dependencies first, in a layer of their own that source changes do not invalidate.
COPY deploy/install-deps.sh deploy/install-deps.sh
RUN deploy/install-deps.sh --no-optional
COPY . .
RUN set -eu; \
    if [ "$GRANCYL_TESTS" = 1 ]; then t="--test --test-label unit"; else t="--no-tests"; fi; \
    BUILD_DIR=/tmp/build PREFIX=/opt/grancyl JOBS="${JOBS:-$(nproc)}" \
      deploy/build.sh --no-bench $t; \
    /opt/grancyl/bin/grancyld --help >/dev/null

# ---- stage 2: runtime ------------------------------------------------------------------
FROM debian:12
COPY deploy/install-deps.sh /tmp/install-deps.sh
RUN /tmp/install-deps.sh --runtime --clean && rm /tmp/install-deps.sh \
 && useradd --system --user-group --home-dir /var/lib/grancyl --no-create-home \
      --shell /usr/sbin/nologin grancyl \
 && install -d -o grancyl -g grancyl -m 0750 /var/lib/grancyl
# Only the programs and the .proto files (grancyl's libraries are linked in statically).
COPY --from=build /opt/grancyl/bin/ /opt/grancyl/bin/
COPY --from=build /opt/grancyl/share/grancyl/ /opt/grancyl/share/grancyl/
COPY examples/ /opt/grancyl/share/grancyl/examples/
COPY deploy/grancyld.example.toml /opt/grancyl/share/grancyl/grancyld.example.toml
ENV PATH=/opt/grancyl/bin:$PATH \
    GOMP_SPINCOUNT=3000
USER grancyl
WORKDIR /var/lib/grancyl
# Run registry, run directories, checkpoints: keep them in a volume across containers.
VOLUME /var/lib/grancyl
EXPOSE 50051
# grancyld checkpoints and pauses running runs on SIGTERM (as PID 1 too: it sigwait()s).
STOPSIGNAL SIGTERM
# grpc.health.v1 Check through the client (the `health` command asks for overall status).
HEALTHCHECK --interval=30s --timeout=10s --start-period=60s --retries=3 \
  CMD ["grancyl-client", "--server", "127.0.0.1:50051", "--timeout", "5", "health"]
# 0.0.0.0: inside the container the published port arrives on the container's own interface,
# not on its loopback. Extra flags go after the image name (docker run ... grancyl
# --max-concurrent-runs 2), or mount a config and pass --config /etc/grancyl/grancyld.toml.
ENTRYPOINT ["grancyld", "--listen", "0.0.0.0:50051", "--data-dir", "/var/lib/grancyl"]
