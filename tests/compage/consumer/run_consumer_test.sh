#!/usr/bin/env bash
# Out-of-tree consumer test: installs the compage build into a temporary prefix, builds the
# project in project/ against it with find_package(compage), installs its plugin into the
# same prefix, and runs it with the installed `compage` (which must find the plugin by
# itself: no --plugin-path, no COMPAGE_PLUGIN_PATH).
#
# usage: run_consumer_test.sh BUILD_DIR PROJECT_DIR CMAKE GENERATOR CXX_COMPILER [CXX_FLAGS]
set -euo pipefail

build_dir=$1
project_dir=$2
cmake=$3
generator=$4
cxx=$5
cxx_flags=${6:-}

work=$(mktemp -d "${TMPDIR:-/tmp}/compage-consumer-XXXXXX")
trap 'rm -rf "$work"' EXIT
prefix=$work/prefix
unset COMPAGE_PLUGIN_PATH

step() { echo "== $*"; }
fail() { echo "FAIL: $*" >&2; exit 1; }
# Runs a command with its output in $work/<name>.log, shown only when it fails.
quiet() {
  local name=$1
  shift
  if ! "$@" > "$work/$name.log" 2>&1; then
    cat "$work/$name.log" >&2
    fail "$name: $*"
  fi
}

step "install $build_dir into $prefix"
quiet install "$cmake" --install "$build_dir" --prefix "$prefix"
test -x "$prefix/bin/compage" || fail "no $prefix/bin/compage"
test -f "$prefix/include/compage/component.hpp" || fail "headers not installed"
test -f "$prefix/share/icom/msg/geometry_msgs/msg/PoseStamped.idl" || fail "the shipped IDL is not installed"
test -f "$prefix/include/icom_messages/geometry_msgs/msg/PoseStamped.hpp" || fail "the shipped message headers are not installed"
test -n "$(find "$prefix" -name libcycloneddsidlicom.so)" || fail "the idlc plugin is not installed"

step "configure and build the consumer against the installed package (no CMAKE_BUILD_TYPE)"
# Without a build type CMake compiles with no optimisation; find_package(compage) defaults it.
quiet configure "$cmake" -S "$project_dir" -B "$work/build" -G "$generator" \
  -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_CXX_FLAGS="$cxx_flags" \
  -DCMAKE_EXPORT_COMPILE_COMMANDS=ON
grep -q '^CMAKE_BUILD_TYPE:STRING=RelWithDebInfo$' "$work/build/CMakeCache.txt" \
  || { grep CMAKE_BUILD_TYPE "$work/build/CMakeCache.txt" >&2; fail "the default build type is not RelWithDebInfo"; }
grep 'hello.cpp' "$work/build/compile_commands.json" | grep -q -- '-O2' \
  || { cat "$work/build/compile_commands.json" >&2; fail "hello.cpp is not compiled with -O2 by default"; }
# An explicit build type is the project's to choose.
quiet configure-debug "$cmake" -S "$project_dir" -B "$work/build-debug" -G "$generator" \
  -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_BUILD_TYPE=Debug
grep -q '^CMAKE_BUILD_TYPE:STRING=Debug$' "$work/build-debug/CMakeCache.txt" || fail "CMAKE_BUILD_TYPE=Debug was overridden"
quiet build "$cmake" --build "$work/build"
# icom_add_messages ran idlc with the installed plugin on the consumer's IDL, which includes a
# shipped type from the installed IDL folder; messages.cpp compiled against the result.
test -f "$work/build/consumer_messages_idl/consumer_msgs/msg/Greeting.hpp" || fail "Greeting.hpp not generated"
grep -q '#include "std_msgs/msg/Header.hpp"' "$work/build/consumer_messages_idl/consumer_msgs/msg/Greeting.hpp" \
  || fail "Greeting.hpp does not include the shipped Header.hpp"
quiet install-consumer "$cmake" --install "$work/build" --prefix "$prefix"
plugin=$(find "$prefix" -name hello.so -path '*/compage/*' | head -n 1)
test -n "$plugin" || fail "hello.so was not installed into the prefix's plugin directory"
echo "plugin: $plugin"

step "compage list finds the installed plugin"
"$prefix/bin/compage" list > "$work/list.out" 2>&1 || { cat "$work/list.out"; fail "compage list"; }
grep -Eq 'hello +periodic +greets at a fixed rate' "$work/list.out" || { cat "$work/list.out"; fail "hello not listed"; }

step "compage config hello | compage validate"
"$prefix/bin/compage" config hello > "$work/hello-default.ini"
"$prefix/bin/compage" validate "$work/hello-default.ini" > "$work/validate.out" 2>&1 \
  || { cat "$work/hello-default.ini" "$work/validate.out"; fail "the default section does not validate"; }

step "compage run hello.ini --duration 1s"
status=0
timeout 60 "$prefix/bin/compage" run "$project_dir/hello.ini" --duration 1s --set "system.name=consumer-$$" > "$work/run.out" 2> "$work/run.err" || status=$?
cat "$work/run.err"
[ "$status" -eq 0 ] || fail "compage run exited with $status"
grep -q '\[greeter\] \[info\] hello from outside the tree #1$' "$work/run.err" || fail "no first greeting"
grep -q '\[greeter\] \[info\] hello from outside the tree #5$' "$work/run.err" || fail "fewer than 5 greetings in 1 s at 20 Hz"
grep -Eq "\[greeter\] \[info\] said 'hello from outside the tree' [0-9]+ times" "$work/run.err" || fail "the destructor did not run"
grep -q 'greeter: [0-9]* iterations' "$work/run.err" || fail "no statistics at shutdown"
grep -q '\[greeter\] \[info\] consumer_msgs::msg::Greeting is registered: true$' "$work/run.err" \
  || fail "the plugin's generated type did not register itself"
echo "consumer test passed"
