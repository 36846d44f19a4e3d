#!/usr/bin/env bash
# tests/fuzz/run.sh [SECONDS] — builds the scene fuzzer (tests/fuzz/CMakeLists.txt) with clang
# into build-fuzz/ and runs it for SECONDS (default 60) on one core, from the seed corpus
# (tests/fuzz/corpus, scenes/, tests/fuzz/regressions) with the dictionary of the format's
# keys (tests/fuzz/scene.dict). New inputs go to build-fuzz/corpus/ (kept between runs, never
# into the source tree); a finding is written to build-fuzz/findings/ and fails the script.
# Prints the figures (runs, coverage, corpus) at the end. Exits 0 with a note, and does
# nothing, where clang has no libFuzzer.
set -euo pipefail
cd "$(dirname "$0")/../.."
seconds=${1:-60}
cxx=${PARTSIM_FUZZ_CXX:-clang++}
probe=$(mktemp -d)
trap 'rm -rf "$probe"' EXIT
printf 'extern "C" int LLVMFuzzerTestOneInput(const unsigned char*, unsigned long) { return 0; }\n' \
  >"$probe/p.cpp"
if ! command -v "$cxx" >/dev/null || ! "$cxx" -fsanitize=fuzzer "$probe/p.cpp" -o "$probe/p" 2>/dev/null; then
  echo "fuzz: $cxx cannot build libFuzzer targets here; skipped (install clang and libclang-rt-14-dev)"
  exit 0
fi
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
cmake -S tests/fuzz -B build-fuzz -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_BUILD_TYPE=None \
  "${launcher[@]}" >/dev/null
cmake --build build-fuzz -j"$(nproc)"
rm -rf build-fuzz/findings
mkdir -p build-fuzz/corpus build-fuzz/findings
# -max_len: mutations stay small (fast runs); the large regression inputs run in full in the
# normal build (FuzzCorpus.* in tests/test_fuzz_corpus.cpp). -timeout: an input that takes
# more than 10 s is a finding too. Leaks are not checked (the run ends at the time limit).
status=0
ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  build-fuzz/fuzz_scene -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=4096 \
  -dict=tests/fuzz/scene.dict -artifact_prefix=build-fuzz/findings/ -print_final_stats=1 \
  build-fuzz/corpus tests/fuzz/corpus scenes tests/fuzz/regressions >build-fuzz/last-run.log 2>&1 ||
  status=$?
grep -E '^(#[0-9]+ +(INITED|DONE)|Done |stat::|SUMMARY|==[0-9]+==)' build-fuzz/last-run.log || true
if [ "$status" -ne 0 ] || ls build-fuzz/findings/* >/dev/null 2>&1; then
  echo "fuzz: FINDING (exit $status): see build-fuzz/findings/ and build-fuzz/last-run.log"
  exit 1
fi
echo "fuzz: no findings in $seconds s"
