#!/usr/bin/env bash
# Every benchmark behind docs/performance.md, in the order the page uses them. Run from the
# checkout on an otherwise idle machine, with the project's venv (.venv) and, for the mosaik
# comparison, a separate venv .venv-mosaik (made here if missing: the project installed beside
# mosaik 3.6 and mosaik-api-v3; the project's own environment stays without mosaik).
#
#   bash benchmarks/run_all.sh          # everything but mosaik at 10,000 houses
#   bash benchmarks/run_all.sh --full   # with mosaik at 10,000 houses (its mosaik run alone took 500 s)
set -euo pipefail
cd "$(dirname "$0")/.."
py=.venv/bin/python
if [ ! -x .venv-mosaik/bin/python ]; then
    python3 -m venv .venv-mosaik
    .venv-mosaik/bin/pip install -q -e . mosaik==3.6.0 mosaik-api-v3
fi
mosaik_houses=(100 1000)
if [ "${1:-}" = "--full" ]; then mosaik_houses+=(10000); fi

$py benchmarks/case1_day.py --houses 100 1000 10000 --pools 1 2 4 --repeat 2
$py benchmarks/in_process.py --houses 100 1000 10000
$py benchmarks/in_process.py --scenario deploy/scenarios/case3.toml --houses 100 --check-minutes 1440
.venv-mosaik/bin/python benchmarks/mosaik_compare.py --houses "${mosaik_houses[@]}"
$py benchmarks/coupling_report.py
$py benchmarks/monitor_overhead.py --repeat 5
$py benchmarks/monitor_overhead.py --repeat 5 --houses 1000
$py benchmarks/powerflow_bench.py
$py benchmarks/zenoh_hops.py
$py benchmarks/security_cost.py --n 2000 --repeat 3
# the day against an earlier checkout (OTHER: a venv where that checkout is installed):
#   $py benchmarks/case1_day.py --houses 100 1000 --pools 1 --repeat 3 --compare-python OTHER/bin/python
.venv/bin/pvcosim run deploy/scenarios/community10000.toml --warmup 0 --out out/bench/community10000
