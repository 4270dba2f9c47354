#!/usr/bin/env bash
# `make train-detector`: render the twin's detector datasets (once), train the built-in detector (resuming from
# its last checkpoint), export it to ONNX in the YOLOv8 layout, evaluate it on detector-val and write the model
# card into services/detector/models/. Long: run it under nice, in the background, with a log.
#   DETECTOR_DATA   where the datasets are rendered (default ~/.cache/bridgeinspect/detector-data; never the repo)
#   TRAIN_IMAGES    first N shots of detector-train (default 240: 4 twin bridges of 60 views)
#   VAL_IMAGES      first N shots of detector-val (default 300: 5 bridges)
#   EPOCHS, ITERS   epochs and iterations per epoch (default 9 x 80 at batch 8 of 256 px crops: 5,760 crops)
#   RUN             run folder with checkpoints and history (default $DETECTOR_DATA/runs/builtin-v1)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../../.." && pwd)"
cd "$ROOT"
export PATH="$ROOT/.tools/bin:$PATH" UV_PYTHON_DOWNLOADS=never UV_PYTHON=python3.11 PYTHONUNBUFFERED=1
DATA="${DETECTOR_DATA:-$HOME/.cache/bridgeinspect/detector-data}"
TRAIN_IMAGES="${TRAIN_IMAGES:-240}" VAL_IMAGES="${VAL_IMAGES:-300}"
EPOCHS="${EPOCHS:-9}" ITERS="${ITERS:-80}"
RUN="${RUN:-$DATA/runs/builtin-v1}"
PY=(nice -n 10 uv run --frozen --no-sync python)

echo "== train-detector: installing the train group (PyTorch CPU/CUDA wheels from PyPI, pycocotools, onnx)" >&2
uv sync --all-packages --frozen --group train -q

render() {  # render NAME LIMIT: skipped when the folder already holds LIMIT labelled images
  local name=$1 limit=$2 dir="$DATA/$1"
  local have; have=$(find "$dir/labels_yolo" -name '*.txt' 2>/dev/null | wc -l)
  if [ "$have" -ge "$limit" ]; then echo "== $name: $have images already rendered in $dir" >&2; return; fi
  echo "== rendering $name (first $limit shots) into $dir" >&2
  "${PY[@]}" -m bridgeinspect.quality_sim.datasets_cli "$name" "$dir" --workers 2 --limit "$limit"
}
render detector-train "$TRAIN_IMAGES"
render detector-val "$VAL_IMAGES"

"${PY[@]}" -m bridgeinspect.detector.training.train --train-dir "$DATA/detector-train" --train-limit "$TRAIN_IMAGES" \
  --val-dir "$DATA/detector-val" --out "$RUN" --epochs "$EPOCHS" --iters "$ITERS" --batch 8 --size 256 \
  --threads 1 --val-crops 48
"${PY[@]}" -m bridgeinspect.detector.training.export "$RUN/last.pt" "$RUN/model.onnx" --imgsz 640 640
"${PY[@]}" -m bridgeinspect.detector.training.evaluate "$RUN/model.onnx" "$DATA/detector-val" \
  --limit "$VAL_IMAGES" --run "$RUN" --models-dir services/detector/src/bridgeinspect/detector/models \
  --docs-dir services/detector/docs
