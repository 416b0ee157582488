#!/usr/bin/env bash
# Re-pack the Warp parts made by ../shared/gpu/stage-warp (.gpu/a, .gpu/b, ~50 MB each) into four parts of
# ~25 MB (.gpu/s0 .. .gpu/s3), each carried by its own short call on a warm device machine:
#   run carry [".gpu/s0"]  bash .gpu/s0/recv.sh        (starts the machine)
#   run carry [".gpu/s1"]  bash .gpu/s1/recv.sh ; then the same for s2
#   run carry [".gpu/s3"]  source .gpu/s3/install.sh && YOUR COMMAND
# (session 7: with the two-part recipe the second call was taken back six times in a row.)
set -euo pipefail
cd "$(git rev-parse --show-toplevel)"
[ -f .gpu/a/part.00 ] || { echo "no .gpu/a/part.00: run bash ../shared/gpu/stage-warp first"; exit 1; }
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
cat .gpu/a/part.00 .gpu/b/part.0* | split -b 26000000 -d - "$tmp/s."
for i in 0 1 2 3; do
  rm -rf .gpu/s$i; mkdir -p .gpu/s$i; mv "$tmp/s.0$i" .gpu/s$i/
  printf 'mkdir -p /tmp/wsph && cp .gpu/s%s/s.0%s /tmp/wsph/ && ls /tmp/wsph\n' $i $i > .gpu/s$i/recv.sh
done
cat > .gpu/s3/install.sh <<'EOS'
# sourced, after .gpu/s0..s2/recv.sh on the same warm machine: unpacks warp into /tmp/wsph/site
set -e
mkdir -p /tmp/wsph && cp .gpu/s3/s.03 /tmp/wsph/
if [ ! -d /tmp/wsph/site/warp ]; then
  cat /tmp/wsph/s.00 /tmp/wsph/s.01 /tmp/wsph/s.02 /tmp/wsph/s.03 | xz -d | (mkdir -p /tmp/wsph/site && tar -C /tmp/wsph/site -xf -)
fi
export PYTHONPATH=/tmp/wsph/site:$PWD${PYTHONPATH:+:$PYTHONPATH}
python3 -c "import warp as wp; wp.init(); print('warp', wp.__version__, wp.get_cuda_devices())"
set +e
EOS
ls -la .gpu/s*
