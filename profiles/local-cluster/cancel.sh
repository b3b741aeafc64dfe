#!/usr/bin/env bash
# Cancel jobs started by submit.sh (their PIDs are the arguments): end each job's process group.
for pid in "$@"; do
    kill -- "-$pid" 2>/dev/null || kill "$pid" 2>/dev/null || true
done
