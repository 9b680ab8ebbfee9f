# ambd in simulation: the daemon with the simulated paper rig, the dashboard,
# and the `amb` CLI as the headless campaign runner for CI jobs.
#
#   podman/docker build -t amb-sim -f docker/Dockerfile .
#   docker run -p 8080:8080 -v amb-data:/data amb-sim            # serve
#   docker run -v $PWD:/job amb-sim campaign /job/paper.json      # run one campaign file, exit with its status
#
# BASE is a build argument so the same file builds where no registry is
# reachable (an imported debootstrap image, see tests/docker/build_and_run.sh).
ARG BASE=debian:bookworm

FROM ${BASE} AS build
RUN apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      build-essential cmake pkg-config gfortran \
      libeigen3-dev libboost1.81-dev nlohmann-json3-dev libvalijson-dev libsqlite3-dev \
      libsundials-dev libslicot-dev liblapack-dev libblas-dev libsodium-dev \
    && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY CMakeLists.txt ./
COPY cmake cmake
COPY rt rt
COPY numerics numerics
COPY app app
COPY cli cli
COPY daemon daemon
COPY schema schema
COPY migrations migrations
COPY web web
COPY tests tests
COPY bench bench
RUN cmake -S . -B /build -DCMAKE_BUILD_TYPE=Release -DAMB_BUILD_TESTS=OFF -DAMB_BUILD_BENCH=OFF -DAMB_WERROR=OFF \
    && cmake --build /build -j"$(nproc)" --target ambd amb \
    && install -D -m 0755 /build/daemon/ambd /out/usr/local/bin/ambd \
    && install -D -m 0755 /build/cli/amb /out/usr/local/bin/amb \
    && mkdir -p /out/usr/local/share/amb && cp -r web migrations schema /out/usr/local/share/amb/

FROM ${BASE}
# Runtime libraries only (no compilers, no -dev packages).
RUN apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      libstdc++6 libgfortran5 liblapack3 libblas3 libslicot0 libsundials-cvode6 \
      libsqlite3-0 libsodium23 curl ca-certificates \
    && rm -rf /var/lib/apt/lists/*
COPY --from=build /out/ /
COPY docker/entrypoint.sh /usr/local/bin/amb-entrypoint
RUN chmod 0755 /usr/local/bin/amb-entrypoint && mkdir -p /data
VOLUME /data
EXPOSE 8080
HEALTHCHECK --interval=10s --timeout=3s --start-period=10s CMD curl -fsS http://127.0.0.1:8080/api/v1/health || exit 1
ENTRYPOINT ["/usr/local/bin/amb-entrypoint"]
CMD ["serve"]
