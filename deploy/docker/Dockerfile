# crowdrl image: `crowdrl` as the entrypoint, run as a non-root user.
#   scripts/image.sh           (buildah, no Docker engine; docs/deploy.md)
#   docker build -f deploy/docker/Dockerfile -t crowdrl:latest \
#     --build-arg CROWDRL_GIT_DESCRIBE=$(git describe --always --dirty) .
#   docker run --rm crowdrl:latest train --run_dir=/runs/demo
# Two stages on Debian 12: the builder has the -dev packages and compiles only
# the crowdrl binary (no tests: they need ../shared/testdata); the runtime
# stage has the shared libraries it links and nothing else.

FROM debian:12 AS builder
RUN apt-get update -qq \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
      build-essential cmake ninja-build ccache pkg-config \
      libtorch-dev libdnnl-dev libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler \
      libeigen3-dev libabsl-dev prometheus-cpp-dev \
 && rm -rf /var/lib/apt/lists/*
# .git is not copied (.dockerignore), so `crowdrl --version` takes the
# commit from this argument. ccache writes to /ccache: scripts/image.sh
# mounts a host folder there so a rebuild recompiles only what changed.
ARG CROWDRL_GIT_DESCRIBE=unknown
ENV CCACHE_DIR=/ccache
WORKDIR /src
COPY . .
RUN cmake -S . -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release \
      -DCROWDRL_BUILD_TESTS=OFF -DCROWDRL_BUILD_BENCH=OFF \
      -DCROWDRL_GIT_DESCRIBE="${CROWDRL_GIT_DESCRIBE}" \
 && cmake --build /build --target crowdrl \
 && install -m 0755 /build/cli/crowdrl /usr/local/bin/crowdrl

FROM debian:12-slim AS runtime
# The runtime libraries of the binary (ldd); the serial OpenBLAS, because the
# pthread one breaks prometheus-cpp's threads (docs/development.md, "BLAS").
RUN apt-get update -qq \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
      libtorch1.13 libdnnl2 libopenblas0-serial libgrpc++1.51 libprotobuf32 \
      libprometheus-cpp-pull1.0 libprometheus-cpp-core1.0 libabsl20220623 \
 && update-alternatives --set libblas.so.3-x86_64-linux-gnu \
      /usr/lib/x86_64-linux-gnu/openblas-serial/libblas.so.3 \
 && rm -rf /var/lib/apt/lists/* \
 && useradd --uid 10001 --create-home --shell /usr/sbin/nologin crowdrl \
 && mkdir -p /runs && chown crowdrl:crowdrl /runs
COPY --from=builder /usr/local/bin/crowdrl /usr/local/bin/crowdrl
COPY configs/ /etc/crowdrl/configs/
# The shipped policies and the GST predictor (env.predictor_model=/etc/crowdrl/models/predictor/gst.pt).
COPY models/ /etc/crowdrl/models/
USER 10001:10001
WORKDIR /runs
# 50051: the learner's gRPC; 9400: learner metrics; 9401: actor metrics.
EXPOSE 50051 9400 9401
ENTRYPOINT ["crowdrl"]
CMD ["--help"]
