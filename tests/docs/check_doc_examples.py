#!/usr/bin/env python3
"""Runs the examples of the documentation, so that they stay true.

A fenced block is checked when an HTML comment (invisible when the page is rendered) stands
right before it:

  <!-- doc-test: run [timeout=N] -->        a ```sh block, run by bash -e -o pipefail in a
                                             scratch folder with a copy of configs/ (system
                                             names made unique) and the build folder as build/; each
                                             command must succeed. A line whose comment says
                                             "Ctrl-C" runs until it is interrupted: it gets
                                             SIGINT after 3 s and must then exit 0.
  <!-- doc-test: excerpt FILE -->           the block is a verbatim excerpt of FILE (a path
                                             in the source tree): code shown from a real,
                                             built and tested file cannot drift from it.
  <!-- doc-test: compile [body]              a ```cpp block, compiled (syntax and warnings,
  declarations the snippet assumes           -Werror) against compage's and icom's headers.
  -->                                        Lines after the first line of the comment are put
                                             before the snippet; with `body` the snippet is the
                                             body of a function.

Usage: check_doc_examples.py --source DIR --build DIR --cxx COMPILER [--include DIR ...] [--define D ...]
       FILE.md ...
Prints one line per checked block and `N passed, N failed` at the end; exit 1 on a failure.
"""

import argparse
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile

MARKER = re.compile(r"<!--\s*doc-test:\s*(run|compile|excerpt)([^\n]*?)(?:\n(.*?))?-->[ \t]*\n([ \t]*)```(\w*)\n(.*?)\n[ \t]*```",
                    re.S)

COMPILE_PRELUDE = """\
#include <chrono>
#include <cstdio>
#include <string>
#include <thread>
#include <utility>
#include <compage/component.hpp>
#include <icom/icom.hpp>
using namespace std::chrono_literals;
"""


def blocks(path):
    text = open(path, encoding="utf-8").read()
    for m in MARKER.finditer(text):
        kind, options, hidden, indent, language, body = m.groups()
        if indent:  # a block inside a list item: its lines carry the fence's indentation
            body = "\n".join(l[len(indent):] if l.startswith(indent) else l for l in body.split("\n"))
        line = text.count("\n", 0, m.start()) + 1
        yield kind, options.split(), hidden or "", language, body, line


def copy_configs(source, target):
    """The shipped configs, each [system] name made unique to this run: two test suites on
    one machine (or a user's system beside the test) never meet through a fixed name."""
    shutil.copytree(source, target, symlinks=True)
    suffix = f"-doc{os.getpid()}"
    for name in os.listdir(target):
        if not name.endswith(".ini"):
            continue
        path = os.path.join(target, name)
        text = open(path, encoding="utf-8").read()
        text = re.sub(r"(\[system\][^\[]*?^name\s*=\s*)([^\s;#]+)", lambda m: m.group(1) + m.group(2) + suffix,
                      text, count=1, flags=re.M | re.S)
        open(path, "w", encoding="utf-8").write(text)


def run_block(args, path, line, body, options):
    timeout = 60
    for option in options:
        if option.startswith("timeout="):
            timeout = int(option.split("=", 1)[1])
    script = ["set -e -o pipefail"]
    for text in body.splitlines():
        if "Ctrl-C" in text.partition("#")[2] and text.strip():
            # runs until interrupted, as a reader would with Ctrl-C
            text = "timeout -s INT --preserve-status 3 " + text.strip()
        script.append(text)
    # Leave nothing running: whatever the block started in the background is stopped.
    script_text = "\n".join(script) + "\n"
    work = tempfile.mkdtemp(prefix="doc-example-")
    try:
        copy_configs(os.path.join(args.source, "configs"), os.path.join(work, "configs"))
        os.symlink(args.build, os.path.join(work, "build"))
        env = dict(os.environ)
        env["PATH"] = os.path.join(args.build, "bin") + os.pathsep + env.get("PATH", "")
        process = subprocess.Popen(["bash", "-c", script_text], cwd=work, env=env,
                                   stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                   start_new_session=True, text=True)
        try:
            output, _ = process.communicate(timeout=timeout)
            rc = process.returncode
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            output, _ = process.communicate()
            rc = f"timed out after {timeout} s"
        finally:
            try:
                os.killpg(process.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        if rc != 0:
            return f"exit {rc}\n--- script\n{script_text}--- output\n{output[-4000:]}"
        return None
    finally:
        shutil.rmtree(work, ignore_errors=True)


def excerpt_block(args, body, options):
    if not options:
        return "excerpt: which file?"
    source = os.path.join(args.source, options[0])
    try:
        text = open(source, encoding="utf-8").read()
    except OSError as e:
        return f"excerpt: {e}"
    if body not in text:
        first = next((l for l in body.splitlines() if l.strip() and l not in text), body.splitlines()[0])
        return f"not a verbatim excerpt of {options[0]}; first line that differs:\n  {first}"
    return None


def compile_block(args, path, line, body, options, hidden):
    source = [COMPILE_PRELUDE, f'#line 1 "{path}:{line} (hidden declarations)"', hidden]
    source.append(f'#line 1 "{path}:{line} (example)"')
    if "body" in options:
        source += ["[[maybe_unused]] static void doc_example() {", body, "}"]
    else:
        source.append(body)
    with tempfile.NamedTemporaryFile("w", suffix=".cpp", delete=False) as f:
        f.write("\n".join(source) + "\n")
        name = f.name
    try:
        command = [args.cxx, "-std=c++20", "-fsyntax-only", "-Wall", "-Wextra", "-Werror",
                   "-Wno-unused", "-Wno-unused-parameter"]
        # the compiler's own system folders stay out: -I/usr/include breaks #include_next
        command += [f"-I{d}" for d in dict.fromkeys(args.include) if d not in ("/usr/include", "/usr/local/include")]
        command += [f"-D{d}" for d in args.define]
        command.append(name)
        result = subprocess.run(command, capture_output=True, text=True, timeout=120)
        if result.returncode != 0:
            return result.stderr[-4000:]
        return None
    finally:
        os.unlink(name)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--source", required=True)
    parser.add_argument("--build", required=True)
    parser.add_argument("--cxx", default="c++")
    parser.add_argument("--include", action="append", default=[])
    parser.add_argument("--define", action="append", default=[])
    parser.add_argument("files", nargs="+")
    args = parser.parse_args()
    args.source = os.path.abspath(args.source)
    args.build = os.path.abspath(args.build)
    passed = failed = 0
    for relative in args.files:
        path = os.path.join(args.source, relative)
        for kind, options, hidden, language, body, line in blocks(path):
            where = f"{relative}:{line}"
            if kind == "run":
                error = run_block(args, where, line, body, options)
            elif kind == "excerpt":
                error = excerpt_block(args, body, options)
            else:
                error = compile_block(args, where, line, body, options, hidden)
            if error:
                failed += 1
                print(f"FAILED {where} ({kind})\n{error}\n", flush=True)
            else:
                passed += 1
                print(f"ok     {where} ({kind})", flush=True)
    print(f"examples: {passed} passed, {failed} failed")
    if passed == 0:
        print("no marked example found: the markers are gone?")
        return 1
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
