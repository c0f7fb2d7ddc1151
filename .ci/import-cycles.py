#!/usr/bin/env python3
"""Finds import circles between the files of each crate of the workspace.

A crate's files form its module tree (from its `mod NAME;` declarations,
starting at src/lib.rs or src/main.rs). A file imports another when its code
(comments left out) names a path into that file's module: `use crate::a::b`,
`use super::x`, `crate::a::b::f(...)`, `super::f`, `self::child::x`. A path
through a re-export (`pub use` in lib.rs or a mod.rs) counts as an import of
the file that defines the name, so a module's use of its own children (the
crate root's flat `pub use` list, a mod.rs dispatching to its files) is
containment, not an import; a child's use of its parent (`super::x`) is.

Prints each circle as `crate: a.rs -> b.rs -> a.rs` and exits 1 if there is
any; exits 0 with a one-line summary otherwise.

Usage: .ci/import-cycles.py [WORKSPACE_ROOT]
"""
import os
import re
import sys

MOD_DECL = re.compile(r"^\s*(?:pub(?:\([^)]*\))?\s+)?mod\s+([A-Za-z_][A-Za-z0-9_]*)\s*;", re.M)
INLINE_MOD = re.compile(r"(?:pub(?:\([^)]*\))?\s+)?mod\s+([A-Za-z_][A-Za-z0-9_]*)\s*\{")
PATH = re.compile(r"\b(crate|super|self)((?:\s*::\s*[A-Za-z_][A-Za-z0-9_]*)+)")
USE = re.compile(r"\buse\s+([^;]*);", re.S)


def strip_comments(text):
    """The code without comments, strings and char literals (kept as blanks)."""
    out = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            i = n if j < 0 else j
        elif text.startswith("/*", i):
            depth, i = 1, i + 2
            while i < n and depth:
                if text.startswith("/*", i):
                    depth, i = depth + 1, i + 2
                elif text.startswith("*/", i):
                    depth, i = depth - 1, i + 2
                else:
                    out.append("\n" if text[i] == "\n" else "")
                    i += 1
        elif c == '"' or (c == "r" and re.match(r'r#*"', text[i:i + 10] or "") and not text[i - 1:i].isalnum()):
            m = re.match(r'r(#*)"', text[i:])
            if c == "r" and m:
                end = '"' + m.group(1)
                j = text.find(end, i + len(m.group(0)))
                i = n if j < 0 else j + len(end)
            else:
                i += 1
                while i < n and text[i] != '"':
                    i += 2 if text[i] == "\\" else 1
                i += 1
            out.append('""')
        elif c == "'" and re.match(r"'(\\.|[^\\'])'", text[i:i + 4] or ""):
            m = re.match(r"'(\\.[^']*|[^\\'])'", text[i:])
            i += len(m.group(0)) if m else 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


class Crate:
    def __init__(self, root, name):
        self.name = name
        self.files = {}  # module path (tuple) -> file path
        self.code = {}  # module path -> code
        src = os.path.join(root, "src")
        for top in ("lib.rs", "main.rs"):
            p = os.path.join(src, top)
            if os.path.exists(p):
                self.load((), p, src)

    def load(self, module, path, folder):
        self.files[module] = path
        with open(path, encoding="utf-8") as f:
            code = strip_comments(f.read())
        self.code[module] = code
        for child in MOD_DECL.findall(code):
            for cand, sub in (
                (os.path.join(folder, child + ".rs"), os.path.join(folder, child)),
                (os.path.join(folder, child, "mod.rs"), os.path.join(folder, child)),
            ):
                if os.path.exists(cand):
                    self.load(module + (child,), cand, sub)
                    break

    def reexports(self, module):
        """name -> absolute path it names, for the `use` items of `module`."""
        out = {}
        for body in USE.findall(self.code.get(module, "")):
            for path in expand_use(body):
                absolute = self.absolute(module, path)
                if absolute and absolute[-1] != "*":
                    out[path[-1] if path[-1] != "self" else path[-2]] = absolute
        return out

    def absolute(self, module, path):
        """The path from the crate root, or None for an outside crate."""
        head, rest = path[0], list(path[1:])
        if head == "crate":
            base = []
        elif head == "self":
            base = list(module)
        elif head == "super":
            base = list(module)[:-1]
            while rest and rest[0] == "super":
                base, rest = base[:-1], rest[1:]
        elif module + (head,) in self.files:
            # A path from a child module (`use child::Item;`).
            base, rest = list(module), [head] + rest
        else:
            return None
        if rest and rest[-1] == "self":
            rest = rest[:-1]
        return tuple(base + rest)

    def target(self, absolute, seen=()):
        """The file module a crate path resolves to (through re-exports)."""
        k = 0
        while k < len(absolute) and absolute[: k + 1] in self.files:
            k += 1
        module = absolute[:k]
        if k < len(absolute):
            name = absolute[k]
            again = self.reexports(module).get(name)
            if again and again not in seen and again != absolute:
                return self.target(again, seen + (absolute,))
        return module

    def edges(self):
        out = {m: set() for m in self.files}
        for module, code in self.code.items():
            for scope, chunk in scopes(module, code):
                for m in PATH.finditer(chunk):
                    segs = [m.group(1)] + [s.strip() for s in m.group(2).split("::") if s.strip()]
                    absolute = self.absolute(scope, segs)
                    if absolute is None:
                        continue
                    self.add(out, module, self.target(absolute))
                for body in USE.findall(chunk):
                    for path in expand_use(body):
                        absolute = self.absolute(scope, path)
                        if absolute is None:
                            continue
                        if absolute[-1] == "*":
                            absolute = absolute[:-1]
                        self.add(out, module, self.target(absolute))
        return out

    def add(self, out, module, target):
        """An edge, unless `target` is `module` itself or inside it: a
        module's use of its own children (the crate root's and a mod.rs's
        dispatch and re-exports) is containment, not an import."""
        if target in self.files and target[: len(module)] != module:
            out[module].add(target)


def scopes(module, code):
    """(module path, text) of the file and of each inline `mod x { }`."""
    found = []
    for m in INLINE_MOD.finditer(code):
        depth, i = 1, m.end()
        while i < len(code) and depth:
            depth += {"{": 1, "}": -1}.get(code[i], 0)
            i += 1
        found.append((m.start(), i, m.group(1)))
    outer, last = [], 0
    for a, b, name in found:
        if a < last:
            continue
        outer.append(code[last:a])
        yield module + (name,), code[a:b]
        last = b
    outer.append(code[last:])
    yield module, "".join(outer)


def expand_use(body):
    """The paths of one `use` tree, each a list of segments."""
    body = re.sub(r"\s+", "", body)
    body = re.sub(r"\bas[A-Za-z_][A-Za-z0-9_]*", "", body)

    def walk(prefix, text):
        parts, depth, cur = [], 0, ""
        for ch in text:
            if ch == "," and depth == 0:
                parts.append(cur)
                cur = ""
                continue
            depth += {"{": 1, "}": -1}.get(ch, 0)
            cur += ch
        parts.append(cur)
        for p in filter(None, parts):
            if "{" in p:
                head, inner = p.split("{", 1)
                segs = [s for s in head.split("::") if s]
                yield from walk(prefix + segs, inner[: inner.rfind("}")])
            else:
                yield prefix + [s for s in p.split("::") if s]

    body = re.sub(r"\bas\b", " as ", body)
    return [p for p in walk([], body) if p]


def cycles(graph):
    """Every elementary circle's smallest representative (Tarjan + DFS)."""
    index, low, stack, on, comps, counter = {}, {}, [], set(), [], [0]

    def strong(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = set()
            while True:
                w = stack.pop()
                on.discard(w)
                comp.add(w)
                if w == v:
                    break
            if len(comp) > 1:
                comps.append(comp)

    sys.setrecursionlimit(10000)
    for v in sorted(graph):
        if v not in index:
            strong(v)
    out = []
    for comp in comps:
        # One shortest circle through each file of the component.
        for start in sorted(comp):
            prev, frontier, found = {start: None}, [start], None
            while frontier and not found:
                nxt = []
                for v in frontier:
                    for w in sorted(graph[v]):
                        if w not in comp:
                            continue
                        if w == start:
                            found = v
                            break
                        if w not in prev:
                            prev[w] = v
                            nxt.append(w)
                    if found:
                        break
                frontier = nxt
            path, v = [], found
            while v is not None:
                path.append(v)
                v = prev[v]
            circle = list(reversed(path))
            k = circle.index(min(circle))
            circle = circle[k:] + circle[:k]
            if circle not in out:
                out.append(circle)
    return out


def main():
    root = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), ".."))
    crates, found = 0, 0
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames[:] = [d for d in dirnames if d not in ("target", ".git", "node_modules") and not d.startswith(".")]
        if "Cargo.toml" in filenames and os.path.isdir(os.path.join(dirpath, "src")):
            crate = Crate(dirpath, os.path.relpath(dirpath, root))
            if not crate.files:
                continue
            crates += 1
            graph = crate.edges()
            for circle in cycles(graph):
                found += 1
                names = [os.path.relpath(crate.files[m], os.path.join(dirpath, "src")) for m in circle]
                print(f"{crate.name}: {' -> '.join(names + names[:1])}")
    if found:
        print(f"import-cycles: {found} circle(s) between files")
        return 1
    print(f"import-cycles: no circles between the files of {crates} crates")
    return 0


if __name__ == "__main__":
    sys.exit(main())
