# spirl container image: a build stage with the -dev packages, and a slim runtime stage with
# only the runtime libraries and the `spirl` binary, running as a non-root user.
#   docker build -f deploy/Dockerfile -t spirl .            (from the repository root)
ARG BASE=debian:bookworm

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
RUN cmake -S . -B /build -DCMAKE_BUILD_TYPE=Release -DSPIRL_BUILD_TESTS=OFF -DSPIRL_BUILD_BENCH=OFF \
 && cmake --build /build -j "$(nproc)" --target spirl

FROM ${BASE}
RUN apt-get update -qq && apt-get install -y -qq --no-install-recommends \
      libmujoco2.2.2 libprotobuf32 libspdlog1.10 libfmt9 libzmq5 && rm -rf /var/lib/apt/lists/* \
 && useradd --create-home --uid 10001 spirl && mkdir -p /runs /models /keys && chown spirl /runs
COPY --from=build /build/spirl /usr/local/bin/spirl
COPY deploy/configs /etc/spirl
USER spirl
WORKDIR /home/spirl
# Servers write their endpoint file once they listen (--endpoint-file /tmp/endpoints);
# clients have no file and stay healthy while their process runs.
HEALTHCHECK --interval=10s --timeout=3s --start-period=60s \
  CMD test ! -e /tmp/expect-endpoints || test -s /tmp/endpoints
ENTRYPOINT ["spirl"]
CMD ["--help"]
