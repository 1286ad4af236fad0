#!/bin/bash
# The same sweep under HyperQueue (https://github.com/It4innovations/hyperqueue): one task per
# shard in a task array; HQ_TASK_ID numbers the tasks from 1, so shard K/N is given directly.
# Start a server and workers first (`hq server start &`, `hq worker start &` on each node or
# through an allocation queue), then:
#
#   examples/cluster/hyperqueue.sh examples/sweep/idapbc_monte_carlo.toml out/mc 16
#   hq job wait last && phrod sweep merge out/mc/shard-* --out out/mc/all
set -euo pipefail
SPEC="${1:?usage: hyperqueue.sh SPEC OUT SHARDS}"
OUT="${2:?usage: hyperqueue.sh SPEC OUT SHARDS}"
N="${3:-16}"
PHROD="${PHROD:-phrod}"
hq submit --array "1-$N" --cpus 4 -- bash -c \
    "\"$PHROD\" sweep \"$SPEC\" --out \"$OUT/shard-\$HQ_TASK_ID\" --shard \"\$HQ_TASK_ID/$N\" --threads 4 --no-plots"
