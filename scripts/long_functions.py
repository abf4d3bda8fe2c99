#!/usr/bin/env python3
"""Lists the functions longer than a limit (default 120 lines) in labial's C++ sources.

    python3 scripts/long_functions.py [--limit 120] [--tests] [PATH...]

PATH: files or folders (default: the repository). Tests (*_test.cc, tests/, testing/) and fuzzers
are left out unless --tests. A function's length runs from the line of its name to the line of
its closing brace; lambdas and local classes count with the function that holds them.

A line-based scan, not a compiler: comments, string and character literals (raw strings too) and
preprocessor lines are blanked first, then braces are matched. A brace opens a function body when
it comes outside any function, after a header that has a parameter list and is not a namespace,
class, struct, union, enum, extern "C" block or an initialiser (`= {`). Member functions defined
in a class count as functions. Output: LINES  FILE:LINE  NAME, longest first; exit status 1 when
any function is over the limit.
"""

import argparse
import os
import re
import sys

SCOPE = re.compile(r'\b(namespace|class|struct|union|enum)\b|\bextern\s*$')


def blank(text):
    """Comments, literals and preprocessor lines replaced by spaces (newlines kept)."""
    out = []
    i, n = 0, len(text)
    at_line_start = True
    while i < n:
        c = text[i]
        if at_line_start and c == '#':
            # Preprocessor line, with its continuations.
            while i < n and text[i] != '\n':
                if text[i] == '\\' and i + 1 < n and text[i + 1] == '\n':
                    out.append(' \n')
                    i += 2
                    continue
                out.append(' ')
                i += 1
            continue
        if c == '\n':
            out.append(c)
            at_line_start = True
            i += 1
            continue
        if not c.isspace():
            at_line_start = False
        if text.startswith('//', i):
            j = text.find('\n', i)
            j = n if j < 0 else j
            out.append(' ' * (j - i))
            i = j
        elif text.startswith('/*', i):
            j = text.find('*/', i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r'[^\n]', ' ', text[i:j]))
            i = j
        elif c == 'R' and text.startswith('"', i + 1) and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == '_')):
            m = re.match(r'R"([^()\\ ]{0,16})\(', text[i:])
            if not m:
                out.append(c)
                i += 1
                continue
            end = text.find(')' + m.group(1) + '"', i + m.end())
            j = n if end < 0 else end + len(m.group(1)) + 2
            out.append(re.sub(r'[^\n]', ' ', text[i:j]))
            i = j
        elif c in '"\'':
            # A digit separator (1'000'000) is no character literal.
            if c == "'" and i > 0 and text[i - 1].isalnum() and i + 1 < n and text[i + 1].isalnum() and text[i - 1].isdigit():
                out.append(' ')
                i += 1
                continue
            j = i + 1
            while j < n and text[j] != c and text[j] != '\n':
                j += 2 if text[j] == '\\' else 1
            j = min(n, j + 1)
            out.append(re.sub(r'[^\n]', ' ', text[i:j]))
            i = j
        else:
            out.append(c)
            i += 1
    return ''.join(out)


def outside_parentheses(header):
    """The header's text outside parentheses (parameters, default arguments)."""
    depth, out = 0, []
    for c in header:
        if c == '(':
            depth += 1
        elif c == ')':
            depth -= 1
        elif depth == 0:
            out.append(c)
    return ''.join(out)


def function_name(header):
    """The name in a function header: what precedes its parameter list (with a macro's args)."""
    h = ' '.join(header.split())
    m = re.match(r'\s*(TEST(_F|_P)?\s*\([^)]*\))', h)
    if m:
        return m.group(1)
    depth = 0
    for k, ch in enumerate(h):
        if ch == '<':
            depth += 1
        elif ch == '>':
            depth = max(0, depth - 1)
        elif ch == '(' and depth == 0:
            m = re.search(r'((?:[A-Za-z_~][\w]*|operator\s*\S+?)(?:\s*::\s*~?[\w]+)*(?:<[^()]*>)?)\s*$', h[:k])
            if m:
                return m.group(1).replace(' ', '')
            return h[:k].split()[-1] if h[:k].split() else '?'
    return '?'


def scan(path):
    """(name, first line, length) of every function body in the file."""
    with open(path, encoding='utf-8', errors='replace') as f:
        text = blank(f.read())
    functions = []
    stack = []  # 'scope', 'init', 'func', 'block'
    header = []  # characters since the last ; { } at namespace or class level
    header_line = None
    line = 1
    opened_at = []
    for ch in text:
        if ch == '\n':
            line += 1
        in_function = 'func' in stack
        if in_function:
            if ch == '{':
                stack.append('block')
            elif ch == '}':
                kind = stack.pop()
                if kind == 'func':
                    name, start = opened_at.pop()
                    functions.append((name, start, line - start + 1))
                    header, header_line = [], None
            continue
        if ch == '{':
            h = ''.join(header)
            stripped = h.strip()
            outside = outside_parentheses(stripped)
            if re.search(r'\)\s*:[^:]', stripped) and re.search(r'[\w>]$', stripped):
                # A brace initialiser in a constructor's initialiser list: the header goes on.
                stack.append('ctorinit')
                continue
            if SCOPE.search(outside):
                stack.append('scope')
            elif '=' in outside and 'operator' not in outside:
                stack.append('init')
            elif '(' in stripped:
                stack.append('func')
                opened_at.append((function_name(stripped), header_line or line))
            else:
                stack.append('scope')
            header, header_line = [], None
            continue
        if ch == '}' and stack and stack[-1] == 'ctorinit':
            stack.pop()
            header.append(' ')
            continue
        if ch == '}':
            if stack:
                stack.pop()
            header, header_line = [], None
            continue
        if ch == ';':
            header, header_line = [], None
            continue
        if stack and stack[-1] == 'init':
            continue
        if header_line is None and not ch.isspace():
            header_line = line
        header.append(ch)
    return functions


def sources(paths, tests):
    for p in paths:
        if os.path.isfile(p):
            yield p
            continue
        for root, dirs, files in os.walk(p):
            dirs[:] = sorted(d for d in dirs if not d.startswith('.') and d != 'build' and (tests or d not in ('tests', 'testing')))
            for f in sorted(files):
                if not f.endswith(('.cc', '.h')):
                    continue
                if not tests and (f.endswith(('_test.cc', '_fuzzer.cc')) or f.startswith('test_')):
                    continue
                yield os.path.join(root, f)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('paths', nargs='*')
    parser.add_argument('--limit', type=int, default=120)
    parser.add_argument('--tests', action='store_true', help='include tests and fuzzers')
    args = parser.parse_args()
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    paths = args.paths or [root]
    found = []
    for path in sources(paths, args.tests):
        for name, start, length in scan(path):
            if length > args.limit:
                found.append((length, os.path.relpath(path, root), start, name))
    for length, path, start, name in sorted(found, key=lambda x: (-x[0], x[1], x[2])):
        print(f'{length:5d}  {path}:{start}  {name}')
    return 1 if found else 0


if __name__ == '__main__':
    sys.exit(main())
