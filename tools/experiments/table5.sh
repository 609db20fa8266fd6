#!/usr/bin/env bash
# The CAM-Convs paper's Table 5 on rendered data, end to end: renders the training and test
# sets, trains every network with the same budget, evaluates each on every test camera,
# measures camera consistency, and writes OUT_DIR/table5.md and OUT_DIR/consistency.md.
#
# usage: tools/experiments/table5.sh OUT_DIR [--tiny] [--jobs N] [--budget N] [--nets LIST]
#   --tiny     the CI configuration: a handful of images and steps, to show the pipeline runs
#   --jobs N   trainings run N at a time, one thread each (default 1)
#   --budget N N times the training steps and rendered training scenes (default 1)
#   --nets LIST  only these networks, comma-separated, from i-s1U,i-s2U,i-s3U,i-s5f64,ii,iii
#              (default all); (ii) and (iii) are always included, the table and the paired
#              differences cover the ones trained
# Steps whose results exist are skipped, and an interrupted training resumes from its last
# checkpoint, so running the same command again continues an interrupted experiment.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
out=${1:?usage: table5.sh OUT_DIR [--tiny] [--jobs N] [--budget N] [--nets LIST]}
shift
tiny=0
jobs=1
budget=1
only=""
while [[ $# -gt 0 ]]; do
  case $1 in
    --tiny) tiny=1 ;;
    --jobs) jobs=${2:?--jobs takes N}; shift ;;
    --budget) budget=${2:?--budget takes N}; shift ;;
    --nets) only=${2:?--nets takes a list}; shift ;;
    *) echo "table5.sh: unknown option $1" >&2; exit 2 ;;
  esac
  shift
done
for n in ${only//,/ }; do
  [[ ,i-s1U,i-s2U,i-s3U,i-s5f64,ii,iii, == *",$n,"* ]] ||
    { echo "table5.sh: unknown network $n" >&2; exit 2; }
done
bin=${CAMDEPTH_BIN:-$root/build}
arch=$root/models/arch/small.json

# Budget: every network trains for the same steps on batches of the same size.
if [[ $tiny == 1 ]]; then
  train_scenes=2 train_views=2 test_scenes=2 test_views=1 steps=2 batch=2 consistency_images=1
else
  train_scenes=250 train_views=4 test_scenes=50 test_views=2 steps=500 batch=4
  consistency_images=40
fi
[[ $budget =~ ^[1-9][0-9]*$ ]] || { echo "table5.sh: --budget takes a positive integer" >&2; exit 2; }
train_scenes=$((train_scenes * budget)) steps=$((steps * budget))
mkdir -p "$out/data" "$out/runs" "$out/eval"
log() { echo "[table5 $(date +%H:%M:%S)] $*" >&2; }

# Cameras, named as in the paper. U: focal length uniform in [72, 128] px.
declare -A sizes=([s1U]=256x192 [s2U]=192x256 [s1s2U]=256x192,192x256 [s3U]=224x224
  [s5f64]=320x320)
declare -A focal=([s1U]=72,128 [s2U]=72,128 [s1s2U]=72,128 [s3U]=72,128 [s5f64]=64,64)
declare -A longest=([s1U]=256 [s2U]=256 [s3U]=224 [s5f64]=320)

# Training sets share their seed, so they hold the same scenes and viewpoints through
# different cameras; the test sets use other scenes.
render() {  # NAME CAMERA SEED SCENES VIEWS
  local dir=$out/data/$1
  [[ -f $dir/.done ]] && return
  log "rendering $1"
  "$bin/camdepth" synth --out "$dir" --seed "$3" --scenes "$4" --views "$5" --sizes "${sizes[$2]}" \
    --f "${focal[$2]}" --spp 1 --threads 1 >/dev/null
  touch "$dir/.done"
}
for c in s1U s2U s1s2U s3U s5f64; do render "train-$c" "$c" 1 $train_scenes $train_views; done
for c in s1U s2U s3U s5f64; do render "test-$c" "$c" 900 $test_scenes $test_views; done

# The networks: (i) a same-camera baseline per test camera, (ii) no CAM-Convs on the mixed
# cameras, (iii) CAM-Convs on the mixed cameras. All use focal-length normalization with
# f_n = 100 as in the paper (rendered pixels all have one size).
declare -A net_data=([i-s1U]=s1U [i-s2U]=s2U [i-s3U]=s3U [i-s5f64]=s5f64 [ii]=s1s2U [iii]=s1s2U)
all_nets=(i-s1U i-s2U i-s3U i-s5f64 ii iii)
# The mixed-camera pair trains first: (ii) against (iii) is the comparison the paper is about,
# so an experiment cut short still has it.
train_order=(ii iii i-s5f64 i-s1U i-s2U i-s3U)
selected() {  # the arguments that --nets keeps, in their order
  for n in "$@"; do
    [[ -z $only || $n == ii || $n == iii || ",$only," == *",$n,"* ]] && echo "$n"
  done
  return 0
}
mapfile -t nets < <(selected "${all_nets[@]}")
mapfile -t train_order < <(selected "${train_order[@]}")
train_net() {
  local net=$1 data=${net_data[$1]} flags=()
  [[ -f $out/runs/$net/model.safetensors ]] && return
  [[ $net == iii ]] || flags+=(--no-camconv)
  log "training $net on $data"
  "$bin/camdepth-train" --arch "$arch" "${flags[@]}" --focal-normalization 100 \
    --data "generic:$out/data/train-$data" --sizes "${sizes[$data]}" --scale-range 1,1 \
    --steps $steps --batch $batch --lr 4e-4 --warmup $((steps / 10)) --schedule cosine \
    --threads 1 --seed 5 --checkpoint-every 50 --out "$out/runs/$net" \
    >"$out/runs/$net.log" 2>&1 || { log "training $net failed, see $out/runs/$net.log"; return 1; }
}
pids=()
for net in "${train_order[@]}"; do
  train_net "$net" &
  pids+=($!)
  while [[ $(jobs -rp | wc -l) -ge $jobs ]]; do wait -n || true; done
done
for p in "${pids[@]}"; do wait "$p"; done

for net in "${nets[@]}"; do
  for t in s1U s2U s3U s5f64; do
    j=$out/eval/$net-$t.json
    [[ -f $j ]] && continue
    log "evaluating $net on $t"
    "$bin/camdepth" eval --model "$out/runs/$net/model.safetensors" \
      --data "generic:$out/data/test-$t" --longest-side "${longest[$t]}" --max-depth 20 \
      --json "$j" >/dev/null 2>&1
  done
done

consistency_data="synth:?seed=31337&scenes=$consistency_images&views=1&sizes=320x240&f=110,110&spp=1"
for net in ii iii; do
  j=$out/eval/consistency-$net.json
  [[ -f $j ]] && continue
  log "camera consistency of $net"
  "$bin/camdepth" consistency --model "$out/runs/$net/model.safetensors" \
    --data "$consistency_data" --json "$j" --markdown "$out/eval/consistency-$net.md" \
    >/dev/null 2>&1
done

# The report.
label() {
  case $1 in
    i-*) echo "(i) ${1#i-} only, no CAM-Convs" ;;
    ii) echo "(ii) s1s2U, no CAM-Convs" ;;
    iii) echo "(iii) s1s2U, CAM-Convs" ;;
  esac
}
paired() {  # A.json B.json: mean and standard error of A - B in abs.rel, image by image
  jq -rn --slurpfile a "$1" --slurpfile b "$2" '
    ($b[0].images | map({(.name): .abs_rel}) | add) as $bm
    | [$a[0].images[] | select($bm[.name] != null) | .abs_rel - $bm[.name]] as $d
    | ($d | length) as $n | ($d | add / $n) as $m
    | (if $n > 1 then ($d | map((. - $m) * (. - $m)) | add) / ($n - 1) / $n | sqrt else 0 end) as $se
    | "\($m * 1000 | round / 1000) ± \($se * 1000 | round / 1000)"'
}
{
  echo "Training: $steps steps of batch $batch for every network ($((steps * batch)) images;"
  echo "$((train_scenes * train_views)) rendered training images per camera set)."
  echo "Test: $((test_scenes * test_views)) rendered images per camera, depth 0.001-20 m."
  echo
  echo "| test | train | abs.rel | sq.rel | rmse | rmse.log | sc.inv | l1.inv | δ<1.25 | δ<1.25² | δ<1.25³ |"
  echo "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
  for t in s1U s2U s3U s5f64; do
    for net in "${nets[@]}"; do
      jq -r --arg t "$t" --arg n "$(label "$net")" '.overall |
        "| \($t) | \($n) | \(.abs_rel*1000|round/1000) | \(.sq_rel*1000|round/1000) | " +
        "\(.rmse*1000|round/1000) | \(.rmse_log*1000|round/1000) | \(.sc_inv*1000|round/1000) | " +
        "\(.l1_inv*1000|round/1000) | \(.["delta_1.25"]*1000|round/1000) | " +
        "\(.["delta_1.25^2"]*1000|round/1000) | \(.["delta_1.25^3"]*1000|round/1000) |"' \
        "$out/eval/$net-$t.json"
    done
  done
  echo
  echo "Paired differences in abs.rel over the same test images, mean ± standard error"
  echo "(negative: the CAM-Conv network is better):"
  echo
  echo "| test | (iii) − (ii) | (iii) − (i) same camera |"
  echo "|---|---:|---:|"
  for t in s1U s2U s3U s5f64; do
    same=$out/eval/i-$t-$t.json
    echo "| $t | $(paired "$out/eval/iii-$t.json" "$out/eval/ii-$t.json") |" \
      "$([[ -f $same ]] && paired "$out/eval/iii-$t.json" "$same" || echo "not trained") |"
  done
} >"$out/table5.md"
{
  echo "Base camera 320x240, f = 110 px; $consistency_images rendered scenes."
  for net in ii iii; do
    echo
    echo "$(label "$net"):"
    echo
    cat "$out/eval/consistency-$net.md"
  done
} >"$out/consistency.md"
cat "$out/table5.md" "$out/consistency.md"
log "done: $out/table5.md, $out/consistency.md"
