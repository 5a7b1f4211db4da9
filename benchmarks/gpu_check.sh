#!/usr/bin/env bash
# DreamerV2 on one CUDA GPU: the update benchmark (ours in float32 and in bfloat16 mixed
# precision, RLlib's DreamerV3, vector and image observations) and a short train() of the thesis
# image configuration in both precisions; prints seconds per update and peak GPU memory.
# Run from anywhere: bash benchmarks/gpu_check.sh
set -euo pipefail
cd "$(dirname "$0")/.."
PY="${PYTHON:-.venv/bin/python}"
export PYTHONPATH="$PWD${PYTHONPATH:+:$PYTHONPATH}"
"$PY" -c 'import sys, torch; sys.exit(0 if torch.cuda.is_available() else "gpu_check.sh: torch sees no CUDA device")'
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv 2>/dev/null || true
"$PY" benchmarks/dreamer_update.py --device cuda --sizes small thesis --obs vector image --repeats 5 --bf16
"$PY" benchmarks/dreamer_gpu_train.py --device cuda
"$PY" benchmarks/dreamer_gpu_train.py --device cuda --precision bfloat16
