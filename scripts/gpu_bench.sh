#!/usr/bin/env bash
# The side-by-side peers run and the roofline on an NVIDIA machine, one command, under 10 minutes:
# glsph on the EGL the driver gives (NVIDIA's where installed), Taichi and Warp on CUDA.
#
#   bash scripts/gpu_bench.sh OUT_DIR            # on the GPU machine (e.g. OUT_DIR=$OUT)
#   bash scripts/gpu_bench.sh --quick OUT_DIR    # a minute: one block per regime (runs on CPU too)
#
# Without nvidia-smi the peers run on the CPU (so the script can be checked anywhere). A peer
# whose package does not import is reported as not installed (pip install -e .[peers] first:
# the GPU machine may have no network). Writes OUT_DIR/peers/peers.md, OUT_DIR/roofline.md,
# OUT_DIR/machine.txt.
set -u
QUICK=""
if [ "${1:-}" = "--quick" ]; then QUICK="--quick"; shift; fi
OUT="${1:-gpu_bench}"
mkdir -p "$OUT"
OUT="$(cd "$OUT" && pwd)"            # absolute: the script runs from the repository root
cd "$(dirname "$0")/.."
DEVICE=cpu
MAX_PAIRS=""
if command -v nvidia-smi >/dev/null 2>&1 && nvidia-smi -L >/dev/null 2>&1; then
    DEVICE=cuda
    MAX_PAIRS="--max-pairs 3e9"        # a GPU shades 10108 particles at 128^3, h = 0.2, in well under a second
fi
{
    date -u
    uname -a
    nvidia-smi -L 2>/dev/null || echo "no nvidia-smi"
    python3 -c "import glsph, moderngl; from glsph.gpu.context import get_context; c = get_context(); \
print(c.info['GL_RENDERER'], '|', c.info['GL_VERSION'])"
    python3 -c "import taichi; print('taichi', taichi.__version__)" 2>&1 | tail -1
    python3 -c "import warp; print('warp', warp.__version__)" 2>&1 | tail -1
    git rev-parse --short HEAD 2>/dev/null
} > "$OUT/machine.txt" 2>&1
cat "$OUT/machine.txt"
LARGE="--large"
[ -n "$QUICK" ] && LARGE=""
# the peers: 7 minutes at most, the roofline 2 (the device's 10-minute limit)
timeout 420 python3 scripts/peers.py $QUICK $LARGE $MAX_PAIRS --device "$DEVICE" --out "$OUT/peers" \
    > "$OUT/peers.log" 2>&1
echo "peers: rc=$? ($OUT/peers/peers.md)"
timeout 120 python3 scripts/roofline.py $QUICK > "$OUT/roofline.md" 2> "$OUT/roofline.log"
echo "roofline: rc=$? ($OUT/roofline.md)"
cat "$OUT/peers/peers.md" "$OUT/roofline.md" 2>/dev/null
