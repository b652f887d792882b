#!/bin/sh
# Proves the server image on a bookworm machine without a Docker engine:
# a debian:bookworm base from debootstrap, docker/Dockerfile's server target built by buildah
# (chroot isolation), the image's root file system exported and slv-server started in it with
# chroot as the image's user, then one session and one step through curl; then the simulator
# image's evaluation job against it, shortened. Prints the image sizes and the seconds from
# start to ready.
#
#   docker/prove.sh    as root; PORT (18080), MIRROR, SECURITY_MIRROR override the defaults
#
# What it makes lives in one mktemp -d folder under /var/tmp, deleted at exit, but only when
# nothing is mounted below it. It leaves three images in podman's storage:
#   podman rmi localhost/slv-server:proof localhost/slv-sim:proof localhost/debian:bookworm
set -eu
cd "$(dirname "$0")/.."

port=${PORT:-18080}
mirror=${MIRROR:-http://deb.debian.org/debian}
security=${SECURITY_MIRROR:-http://deb.debian.org/debian-security}
url=http://127.0.0.1:$port
frame=docs/images/scene_front_64.png
joints='[0, -0.785, 0, -2.356, 0, 1.571, 0.785, 0.04]'

say() { echo "prove: $*"; }
fail() { echo "prove: $*" >&2; exit 1; }

[ "$(id -u)" -eq 0 ] || fail "run as root: debootstrap, buildah's chroot isolation and chroot need it"
[ -f models/default/config.json ] || fail "no models/default (scripts/train-default.sh makes it)"

# ---- tools (their packages are named in scripts/install-deps.sh)
scripts/install-deps.sh --container
for tool in podman buildah debootstrap chroot curl jq findmnt; do
  command -v "$tool" >/dev/null || fail "no $tool after scripts/install-deps.sh --container"
done

# ---- the work folder and its clean-up
work=$(mktemp -d /var/tmp/slv-prove.XXXXXX)
case $work in /var/tmp/slv-prove.?*) ;; *) fail "unexpected work folder \"$work\"" ;; esac
pid=""
ctr=""

# Mount points at or below $1. findmnt -R with a target would list the submounts of the file
# system holding $1 (that is, of /), so take the whole table and keep the prefix. Fails, rather
# than answering "none", when the table cannot be read.
mounts_under() {
  all=$(findmnt -rn -o TARGET) || return 1
  printf '%s\n' "$all" | grep -qx / || return 1
  printf '%s\n' "$all" | awk -v d="$1" '$0 == d || index($0, d "/") == 1'
}

cleanup() {
  status=$?
  trap - EXIT
  set +e
  if [ -n "$pid" ]; then kill "$pid" 2>/dev/null; wait "$pid" 2>/dev/null; fi
  if [ -n "$ctr" ]; then podman rm "$ctr" >/dev/null 2>&1; fi
  # This script mounts nothing; debootstrap mounts proc and sys in its target and may leave them
  # after a failure. Unmount those, deepest first, and delete nothing while any remains.
  for m in $(mounts_under "$work" | sort -r); do umount "$m"; done
  left=$(mounts_under "$work") || left="(cannot read the mount table)"
  if [ -n "$left" ]; then
    echo "prove: mounted below $work, so it is kept:" >&2
    echo "$left" >&2
    exit 1
  fi
  rm -rf --one-file-system -- "${work:?}"
  exit "$status"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

# ---- 1. debian:bookworm from Debian's mirror (no image registry is reachable)
say "debootstrap bookworm into $work/base"
base=$work/base
debootstrap --variant=minbase bookworm "$base" "$mirror"
left=$(mounts_under "$base") && [ -z "$left" ] || fail "debootstrap left mounts: $left"
# The suites Docker's debian:bookworm has; and no host DNS settings baked into the image.
cat >"$base/etc/apt/sources.list" <<EOF
deb $mirror bookworm main
deb $mirror bookworm-updates main
deb $security bookworm-security main
EOF
rm -f "${base:?}/etc/resolv.conf"
# Nor package caches, as Docker's debian images have none (the builds run apt-get update).
rm -rf "${base:?}"/var/cache/apt/archives/*.deb "${base:?}"/var/lib/apt/lists/*
say "base: $(du -sh --apparent-size "$base" | cut -f1)"
tar -C "$base" --numeric-owner -c . | podman import - debian:bookworm >/dev/null

# ---- 2. the images, built as docker/Dockerfile says (niced: training may hold the CPUs).
# --layers keeps the stages' layers, so the second image reuses the build stage of the first.
build_image() {  # TARGET: the image localhost/slv-TARGET:proof
  say "buildah bud --target $1"
  nice -n 10 buildah bud --isolation chroot --format docker --layers --pull-never \
    --build-arg BASE=localhost/debian:bookworm --ignorefile docker/Dockerfile.dockerignore \
    -f docker/Dockerfile --target "$1" -t "slv-$1:proof" .
}

# ---- 3. an image's root file system, to run without a container engine (never started, so
# no network)
export_rootfs() {  # IMAGE DIR
  ctr=$(podman create --network none "$1")
  podman export -o "$work/rootfs.tar" "$ctr"
  podman rm "$ctr" >/dev/null
  ctr=""
  mkdir "$2"
  tar -C "$2" --numeric-owner -xf "$work/rootfs.tar"
  rm -f "${work:?}/rootfs.tar"
}

build_image server
size=$(podman image inspect --format '{{.Size}}' localhost/slv-server:proof)
rootfs=$work/rootfs
export_rootfs localhost/slv-server:proof "$rootfs"

# ---- 4. slv-server in it as uid 10001, with no /proc and no /dev mounted (the code reads
# neither, as far as a reading shows; a failure here says otherwise). chroot applies none of the
# image's ENV, and env -i keeps the host's SLV_* out: the flags name host, port and model.
say "slv-server in $rootfs on $url"
log=$work/server.log
chroot=$(command -v chroot)  # in /usr/sbin, which the server's PATH leaves out
t0=$(date +%s.%N)
env -i PATH=/usr/bin:/bin "$chroot" --userspec=10001:10001 "$rootfs" /opt/slv/bin/slv-server \
  --host 127.0.0.1 --port "$port" --model /opt/slv/models/default --drain-seconds 1 2>"$log" &
pid=$!
i=0
until [ "$(curl -s -o /dev/null -w '%{http_code}' "$url/v2/health/ready" || true)" = 200 ]; do
  if ! kill -0 "$pid" 2>/dev/null || grep -q -e '"fatal"' -e 'error while loading' "$log"; then
    cat "$log" >&2
    fail "slv-server stopped before it was ready"
  fi
  i=$((i + 1))
  [ "$i" -le 600 ] || { cat "$log" >&2; fail "not ready after 60 s"; }
  sleep 0.1
done
t1=$(date +%s.%N)

# ---- 5. one session and one step, as README.md's curl examples (create answers 201)
code=$(curl -s -o "$work/session.json" -w '%{http_code}' -F instruction='Lift the red cube' \
  -F image=@"$frame" -F joints="$joints" "$url/v1/sessions")
[ "$code" = 201 ] || fail "POST /v1/sessions: $code, not 201: $(cat "$work/session.json")"
jq -e '(.session_id | test("^[0-9a-f]{32}$")) and (.slv | length > 0)
       and (.er.loss | length > 0) and (.decoded_instruction | type == "string")' \
  "$work/session.json" >/dev/null || fail "POST /v1/sessions: $(cat "$work/session.json")"
id=$(jq -r .session_id "$work/session.json")
code=$(curl -s -o "$work/step.json" -w '%{http_code}' -F image=@"$frame" -F joints="$joints" \
  "$url/v1/sessions/$id/step")
[ "$code" = 200 ] || fail "POST /v1/sessions/$id/step: $code, not 200: $(cat "$work/step.json")"
jq -e '(.joint_targets | length == 8 and all(type == "number")) and (.step | type == "number")' \
  "$work/step.json" >/dev/null || fail "POST /v1/sessions/$id/step: $(cat "$work/step.json")"

# ---- 6. the simulator image's job of docker/compose.yaml, shortened: one episode per task and
# case with ER, 20 control steps each, through the server above. As the server, it runs with no
# /proc and no /dev, and chroot applies none of the image's ENV (MESA_SHADER_CACHE_DISABLE).
build_image sim
sim_size=$(podman image inspect --format '{{.Size}}' localhost/slv-sim:proof)
simfs=$work/simfs
export_rootfs localhost/slv-sim:proof "$simfs"
say "slv-sim eval in $simfs against $url"
env -i PATH=/usr/bin:/bin MESA_SHADER_CACHE_DISABLE=true "$chroot" --userspec=10001:10001 \
  "$simfs" /opt/slv/bin/slv-sim --scene /opt/slv/share/assets/panda_scene.xml eval \
  --server "$url" --out /results --episodes 1 --step-limit 20 --conditions er ||
  fail "slv-sim eval in the sim image failed"
jq -e '.episodes == 6 and (.model_versions | length == 1)' "$simfs/results/summary.json" \
  >/dev/null || fail "slv-sim eval: $(cat "$simfs/results/summary.json")"
jq -s -e 'length == 6 and all(has("error") | not)' "$simfs"/results/episodes/er/*.json \
  >/dev/null || fail "slv-sim eval: an episode failed to run (results/episodes/er/*.json)"

# ---- 7. SIGTERM drains and exits 0
kill -TERM "$pid"
rc=0
wait "$pid" || rc=$?
pid=""
[ "$rc" -eq 0 ] || { cat "$log" >&2; fail "slv-server exited $rc after SIGTERM"; }

say "image localhost/slv-server:proof: $size bytes ($(numfmt --to=iec "$size"))"
say "image localhost/slv-sim:proof: $sim_size bytes ($(numfmt --to=iec "$sim_size"))"
say "start to ready: $(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.2f", b - a }') s"
say "session $id created, one step answered, 6 slv-sim episodes, exit 0 after SIGTERM"
