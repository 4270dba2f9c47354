#!/usr/bin/env bash
# `make train-segmenter`: build the supervoxel graphs of the training twins (once; cached), train the
# SC-Transformer, export it to ONNX with its recipe, score it and the region-growing baseline on the held-back
# val twins 1001-1004, and write the bundled model and its card into services/mapper/src/bridgeinspect/mapper/models/.
# Long on a shared 2-core machine: run it under nice, in the background, with a log.
#   SEGMENTER_DATA  graph cache (default .data/segmenter-graphs, gitignored)
#   TRAIN_SEEDS     train-family twins (default 1-6,16-20: the bundled model's; the last is held out of training)
#   STEPS, CROP     training steps and nodes per crop (default 500 x 4000)
#   REFINE_SEEDS    train-family twins the graph network never saw, for the per-voxel refiner (default 10,21)
#   REFINE_SEEN     the network's own training twins the refiner also learns from (default 4,5,17: concrete ones)
# v2 = the v1 graph network (trained as above) with the per-voxel refiner (voxelrefine.py) packed in its file.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../../.." && pwd)"
cd "$ROOT"
export PATH="$ROOT/.tools/bin:$PATH" UV_PYTHON_DOWNLOADS=never UV_PYTHON=python3.11 PYTHONUNBUFFERED=1
# One thread: on a shared, oversubscribed machine two OpenMP threads wait on each other (measured: 5x slower).
export OMP_NUM_THREADS=1
DATA="${SEGMENTER_DATA:-.data/segmenter-graphs}"
RUN="${RUN:-.data/segmenter-run}"
SEEDS="${TRAIN_SEEDS:-1-6,16-20}" STEPS="${STEPS:-500}" CROP="${CROP:-4000}"
REFINE="${REFINE_SEEDS:-10,21}" SEEN="${REFINE_SEEN:-4,5,17}"
MODELS=services/mapper/src/bridgeinspect/mapper/models
PY=(nice -n 10 uv run --frozen --no-sync python)

echo "== train-segmenter: installing the train group (PyTorch and onnx from PyPI)" >&2
uv sync --all-packages --frozen --group train -q
"${PY[@]}" services/mapper/training/make_graphs.py --out "$DATA" --family train --seeds "$SEEDS"
"${PY[@]}" services/mapper/training/train.py --graphs "$DATA/train" --holdout 1 --steps "$STEPS" --crop "$CROP" \
  --d 48 --layers 3 --threads 1 --seed 19 --out "$RUN"
mkdir -p "$MODELS"
cp "$RUN/model.onnx" "$MODELS/sc-transformer-v1.onnx"
"${PY[@]}" services/mapper/bench/segmentation_study.py --twins 4 --first-seed 1001 --json "$RUN/study.json" \
  --model "$MODELS/sc-transformer-v1.onnx" --cache "$RUN/val-cache"
"${PY[@]}" services/mapper/training/card.py "$RUN" "$MODELS/sc-transformer-v1.card.json"
# the refiner: the held-out twin 20's graph, new unseen twins' graphs, voxels with v1's probabilities, training
mkdir -p "$DATA/refine/train"
cp -n "$DATA/train/twin-00020.npz" "$DATA/refine/train/"
"${PY[@]}" services/mapper/training/make_graphs.py --out "$DATA/refine" --family train --seeds "$REFINE"
"${PY[@]}" services/mapper/training/make_voxels.py --graphs "$DATA/refine/train" --out "$DATA/voxels-unseen" \
  --model "$MODELS/sc-transformer-v1.onnx"
"${PY[@]}" services/mapper/training/make_voxels.py --graphs "$DATA/train" --seeds "$SEEN" --out "$DATA/voxels-seen" \
  --model "$MODELS/sc-transformer-v1.onnx"
"${PY[@]}" services/mapper/training/train_refiner.py --voxels "$DATA/voxels-unseen" "$DATA/voxels-seen" \
  --model "$MODELS/sc-transformer-v1.onnx" --out "$RUN-v2" --name sc-transformer-v2 \
  --steps 800 --batch 2048 --holdout 1 --no-score
"${PY[@]}" services/mapper/training/score_refiner.py "$RUN-v2/model.onnx" "$DATA/voxels-unseen/twin-00021.npz"
cp "$RUN-v2/model.onnx" "$MODELS/sc-transformer-v2.onnx"
"${PY[@]}" services/mapper/bench/segmentation_study.py --twins 4 --first-seed 1001 --methods sc \
  --model "$MODELS/sc-transformer-v2.onnx" --cache "$RUN/val-cache" --json "$RUN-v2/study.json"
"${PY[@]}" services/mapper/training/card.py "$RUN-v2" "$MODELS/sc-transformer-v2.card.json" \
  --v1-card "$MODELS/sc-transformer-v1.card.json"
