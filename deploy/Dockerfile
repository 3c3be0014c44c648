# spirl container image: a slim runtime stage with only the runtime libraries and the
# `spirl` binary, running as a non-root user, and two ways to fill it:
#   docker build -f deploy/Dockerfile -t spirl .             builds spirl from source inside
#                                                            (the build stage, -dev packages)
#   docker build -f deploy/Dockerfile --target prebuilt -t spirl .
#                                                            takes build/spirl from the host
#                                                            (a bookworm build of this tree;
#                                                            CI uses it to build once)
ARG BASE=debian:bookworm

FROM ${BASE} AS runtime
RUN apt-get update -qq && apt-get install -y -qq --no-install-recommends \
      libmujoco2.2.2 libprotobuf32 libspdlog1.10 libfmt9 libzmq5 && rm -rf /var/lib/apt/lists/* \
 && useradd --create-home --uid 10001 spirl && mkdir -p /runs /models /keys && chown spirl /runs
COPY deploy/configs /etc/spirl
USER spirl
WORKDIR /home/spirl
# Servers write their endpoint file once they listen (--endpoint-file /tmp/endpoints);
# clients have no file and stay healthy while their process runs.
HEALTHCHECK --interval=10s --timeout=3s --start-period=60s \
  CMD test ! -e /tmp/expect-endpoints || test -s /tmp/endpoints
ENTRYPOINT ["spirl"]
CMD ["--help"]

# The host's build/spirl (stages after this one are not built with --target prebuilt).
FROM runtime AS prebuilt
COPY build/spirl /usr/local/bin/spirl

FROM ${BASE} AS build
RUN apt-get update -qq && apt-get install -y -qq --no-install-recommends \
      build-essential cmake pkg-config libeigen3-dev libmujoco-dev libqhull-dev libgl-dev \
      libzmq3-dev cppzmq-dev libsodium-dev libprotobuf-dev protobuf-compiler libspdlog-dev \
      libcli11-dev && rm -rf /var/lib/apt/lists/*
WORKDIR /src
# Only what the build needs, so edits to docs, tests or scripts keep the cached layers.
COPY CMakeLists.txt ./
COPY proto proto
COPY common common
COPY env_spec env_spec
COPY envs envs
COPY collect collect
COPY replay replay
COPY learner learner
COPY train train
COPY actor actor
COPY cli cli
# The image runs wherever it is pulled: portable x86-64-v3 (AVX2), not the build machine's ISA.
RUN cmake -S . -B /build -DCMAKE_BUILD_TYPE=Release -DSPIRL_ARCH=x86-64-v3 -DSPIRL_BUILD_TESTS=OFF -DSPIRL_BUILD_BENCH=OFF \
 && cmake --build /build -j "$(nproc)" --target spirl

# The default image: spirl built from source above.
FROM runtime
COPY --from=build /build/spirl /usr/local/bin/spirl
