#!/usr/bin/env bash
# Fuzz every parser for SECONDS each (default 600), one target after another:
#   fuzz/run.sh [SECONDS] [TARGET...]
# Needs a nightly toolchain and cargo-fuzz (`cargo install cargo-fuzz`). The seed corpus in
# fuzz/corpus/ is read, new inputs go to target/fuzz-corpus/, crashes to fuzz/artifacts/.
set -euo pipefail
cd "$(dirname "$0")"
seconds="${1:-600}"
shift || true
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  targets=(robot_toml geometry_toml trajectory_toml study_toml catalogue_toml lab_text value_lists force_and_lab_yaml request_json)
fi
for t in "${targets[@]}"; do
  work="../target/fuzz-corpus/$t"
  mkdir -p "$work"
  echo "== $t: $seconds s"
  cargo +nightly fuzz run -O "$t" "$work" "corpus/$t" -- \
    -max_total_time="$seconds" -max_len=8192 -rss_limit_mb=4096 -print_final_stats=1
done
