# slv-server and slv-sim images (DESIGN §8). Built from the repository root:
#
#   docker build -f docker/Dockerfile -t slv-server .              the server (default target)
#   docker build -f docker/Dockerfile --target sim -t slv-sim .    the simulator client
#   buildah bud --format docker --ignorefile docker/Dockerfile.dockerignore \
#     -f docker/Dockerfile --target server -t slv-server .
#
# Docker (BuildKit) reads docker/Dockerfile.dockerignore next to this file by name; buildah and
# podman need --ignorefile, and --format docker, since the OCI format drops HEALTHCHECK.
# No image is pulled here but BASE: only Debian's apt mirror is reachable from the build
# machines, so BASE must already be in local storage (docker/prove.sh makes one with debootstrap
# and tags it debian:bookworm).
ARG BASE=debian:bookworm

# ---- build: the install script's --compile packages, and the project's CMake configure ------
FROM ${BASE} AS build
# Portable code instead of -march=native; x86-64-v3 (AVX2, FMA) suits most current servers.
ARG SLV_MARCH=x86-64-v2
WORKDIR /src
# The script first and alone, so that its layer (the whole toolchain) survives source edits.
COPY scripts/install-deps.sh scripts/
RUN scripts/install-deps.sh --compile
COPY . .
RUN cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DSLV_NATIVE=OFF \
      -DSLV_TESTS=OFF -DSLV_BENCH=OFF -DCMAKE_CXX_FLAGS="-march=${SLV_MARCH}" \
 && cmake --build build --target slv-server slv-sim \
 && strip build/server/slv-server build/sim_client/slv-sim

# ---- runtime: the unprivileged user; each image below adds only the libraries it needs -------
FROM ${BASE} AS runtime
COPY scripts/install-deps.sh /usr/local/lib/slv/install-deps.sh
RUN groupadd --system --gid 10001 slv \
 && useradd --system --uid 10001 --gid 10001 --no-create-home --home-dir /nonexistent \
      --shell /usr/sbin/nologin slv

# ---- sim: slv-sim with its MuJoCo scene ----------------------------------------------------
FROM runtime AS sim
RUN /usr/local/lib/slv/install-deps.sh --runtime-sim \
 && apt-get clean && rm -rf /var/lib/apt/lists/* /usr/local/lib/slv
COPY --from=build /src/build/sim_client/slv-sim /opt/slv/bin/
# slv-sim's default scene path is compiled in as the build's source folder
# (SLV_SIM_ASSETS_DIR=/src/sim_client/assets); the entrypoint names the installed copy with the
# top-level --scene flag, which has to come before the subcommand.
COPY sim_client/assets/ /opt/slv/share/assets/
# Results go to a volume here; a new named volume takes the folder's owner from the image.
RUN install -d -o 10001 -g 10001 /results
# No home and maybe a read-only root: Mesa's shader cache would have nowhere to go.
ENV MESA_SHADER_CACHE_DISABLE=true
USER 10001:10001
ENTRYPOINT ["/opt/slv/bin/slv-sim", "--scene", "/opt/slv/share/assets/panda_scene.xml"]
CMD ["--help"]

# ---- server (last, so the default target): slv-server and the shipped model ---------------
# The server needs no scene assets (server/ and model/ never touch MuJoCo).
FROM runtime AS server
RUN /usr/local/lib/slv/install-deps.sh --runtime \
 && apt-get clean && rm -rf /var/lib/apt/lists/* /usr/local/lib/slv
COPY --from=build /src/build/server/slv-server /opt/slv/bin/
COPY models/default/ /opt/slv/models/default/
# The server binds 127.0.0.1 unless told otherwise; in a container it must take every interface.
ENV SLV_HOST=0.0.0.0 SLV_MODEL=/opt/slv/models/default
USER 10001:10001
EXPOSE 8080
# Liveness through the binary itself (the image has no curl); Kubernetes ignores this and uses
# its own probes (docker/k8s/deployment.yaml).
HEALTHCHECK --interval=10s --timeout=3s --start-period=20s --retries=3 \
  CMD ["/opt/slv/bin/slv-server", "--healthcheck"]
# Exec form: slv-server is PID 1 and gets SIGTERM itself. It blocks the signal and sigwait()s
# for it, so no init is needed; on SIGTERM it drains (main.cpp) and exits 0.
STOPSIGNAL SIGTERM
ENTRYPOINT ["/opt/slv/bin/slv-server"]
