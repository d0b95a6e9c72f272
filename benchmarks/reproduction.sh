#!/usr/bin/env bash
# The reproduction tables and plots of docs/benchmarks.md, from the records in benchmarks/results/.
set -euo pipefail
cd "$(dirname "$0")/.."
S="python benchmarks/summarize.py"
R=benchmarks/results
echo "## Hopper-v5, constant:8, 300k"
$S $R/hopper-c8-table.jsonl $R/hopper-c8-noupdates.jsonl $R/hopper-c8-default.jsonl:frameskip \
    --plot docs/img/repro-hopper-c8.png --title "Hopper-v5 · constant:8 · 300k steps"
echo "## Hopper-v5, uniform:10, 200k"
$S $R/hopper-u10-table.jsonl $R/hopper-c8-table.jsonl:ideal --at 200000 \
    --plot docs/img/repro-hopper-u10.png --title "Hopper-v5 · uniform:10 · 200k steps"
echo "## PointMaze_Medium-v3, constant:8, 100k"
$S $R/maze-c8-table.jsonl \
    --plot docs/img/repro-pointmaze-c8.png --title "PointMaze_Medium-v3 · constant:8 · 100k steps"
echo "## sc-VAE ablation, Hopper-v5, constant:8, 300k"
$S $R/hopper-c8-ablation.jsonl $R/hopper-c8-noupdates.jsonl \
    --plot docs/img/repro-ablation.png --title "Hopper-v5 · constant:8 · sc-VAE ablation"
echo "## MARS with TD3, DDPG, PPO, Hopper-v5, constant:8, 300k"
$S $R/hopper-c8-algos.jsonl $R/hopper-c8-noupdates.jsonl \
    --plot docs/img/repro-algos.png --title "Hopper-v5 · constant:8 · MARS with three learners"
