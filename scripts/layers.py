#!/usr/bin/env python3
"""Reads the imports of drmap's sources and checks them against the layers of ARCHITECTURE.md.

    scripts/layers.py            # every arrow against the table, every import loop; exit 1 if any
    scripts/layers.py --graph    # also print the layer-to-layer arrows with their counts

An import is any path `crate::a::b` (in `use` or inline) outside comments and `#[cfg(test)]`
modules (tests may reach any layer), `super::` paths resolved relative to the file, and, in
python/src, any `drmap::a::b`. Each path is resolved to the file that defines its longest prefix.
Two checks:

1. Layers: the layer of the importing file may import the layer of the imported file only where
   ALLOWED says so (ARCHITECTURE.md's table; a layer may always import itself).
2. Loops: no cycle in the file graph (a `mod.rs` declaring its children is not an import).

A regex reader, not a compiler: a path written in a string would count. It is enough for this
code base, whose paths are all written out in `use` lines or as `crate::x::y`.
"""
import os
import re
import sys

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")

# Which layer each file is in: the first matching prefix of its path (relative to the root).
LAYERS = [
    ("src/error.rs", "ground"),
    ("src/values.rs", "ground"),
    ("src/slice.rs", "ground"),
    ("src/interrupt.rs", "ground"),
    ("src/ranks.rs", "ground"),
    ("src/geometry.rs", "ground"),
    ("src/model/", "model"),
    ("src/load/", "load"),
    ("src/algorithm/", "algorithm"),
    ("src/indices/", "indices"),
    ("src/engine/", "engine"),
    ("src/export/", "export"),
    ("src/run/", "run"),
    ("src/analysis/", "analysis"),
    ("src/testing.rs", "testing"),
    ("src/lib.rs", "root"),
    ("src/cli/", "faces"),
    ("src/explore/", "faces"),
    ("src/main.rs", "faces"),
    ("python/src/", "faces"),
]

# ARCHITECTURE.md's "may import" column. The table names the layers directly below; where a
# layer is reached through one it may name (a run chooses the arm: the loaders and the model),
# the lower layers are listed here too.
ALLOWED = {
    "ground": set(),
    "model": {"ground"},
    "algorithm": {"model", "ground"},
    "load": {"model", "algorithm", "ground"},
    "indices": {"algorithm", "model", "ground"},
    "engine": {"indices", "algorithm", "model", "ground"},
    "export": {"ground"},
    "run": {"engine", "indices", "export", "load", "algorithm", "model", "ground"},
    "analysis": {"run", "export", "algorithm", "indices", "load", "model", "ground"},
    # Test support (random chains, jobs): used by tests and benches only.
    "testing": {"engine", "indices", "load", "algorithm", "model", "ground"},
    "root": None,  # lib.rs declares the modules
    "faces": {"run", "analysis", "export", "indices", "load", "model", "ground", "faces"},
}

# Arrows the table does not draw but the code's subject asks for, each with its reason.
EXCEPTIONS = {
    # `drmap bench` measures the engines themselves: it opens each backend, counts the twins'
    # operations and reads the SIMD width. Its subject is the engine layer.
    ("src/analysis/bench/", "engine"),
}

PATH = re.compile(r"\b(crate|drmap)((?:::[A-Za-z_][A-Za-z0-9_]*)+)")
USE = re.compile(r"\buse\s+((?:crate|super|self|drmap)(?:::)[^;]*);", re.S)


def layer_of(rel):
    for prefix, layer in LAYERS:
        if rel == prefix or (prefix.endswith("/") and rel.startswith(prefix)):
            return layer
    return None


def strip(text):
    """The text without comments, strings and #[cfg(test)] modules."""
    text = re.sub(r"//[^\n]*", "", text)
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    text = re.sub(r'"(?:\\.|[^"\\])*"', '""', text)
    out, i = [], 0
    for m in re.finditer(r"#\[cfg\(test\)\]\s*(?:pub\s+)?mod\s+\w+\s*\{", text):
        if m.start() < i:
            continue
        out.append(text[i : m.start()])
        depth, j = 1, m.end()
        while j < len(text) and depth:
            depth += {"{": 1, "}": -1}.get(text[j], 0)
            j += 1
        i = j
    out.append(text[i:])
    return "".join(out)


def module_of(rel):
    """`src/engine/cpu/mod.rs` → ['engine', 'cpu']; python/src files → ['<python>', …]."""
    parts = rel.split("/")
    if parts[0] == "python":
        return ["<python>"] + [p[:-3] for p in parts[2:] if p not in ("lib.rs", "mod.rs")]
    mods = parts[1:]
    last = mods[-1]
    mods = mods[:-1] + ([] if last in ("lib.rs", "mod.rs", "main.rs") else [last[:-3]])
    return mods


def resolve(segments, files):
    """The file that defines the longest prefix of `segments` (crate-relative)."""
    for k in range(len(segments), 0, -1):
        base = "src/" + "/".join(segments[:k])
        for cand in (base + ".rs", base + "/mod.rs"):
            if cand in files:
                return cand
    return None


def expand_use(tree):
    """`a::{b, c::{d, e}}` → ['a::b', 'a::c::d', 'a::c::e'] (only the paths' heads matter)."""
    tree = re.sub(r"\s+", "", tree)
    m = re.match(r"^(.*?)::\{(.*)\}$", tree)
    if not m:
        return [tree]
    head, body = m.groups()
    items, depth, cur = [], 0, ""
    for ch in body:
        if ch == "," and depth == 0:
            items.append(cur)
            cur = ""
            continue
        depth += {"{": 1, "}": -1}.get(ch, 0)
        cur += ch
    items.append(cur)
    out = []
    for it in items:
        if it:
            out += [head + "::" + x for x in expand_use(it)]
    return out


def imports(rel, text, files):
    mod = module_of(rel)
    python = mod[:1] == ["<python>"]
    found = set()
    body = strip(text)
    paths = []
    for m in USE.finditer(body):
        paths += expand_use(m.group(1))
    for m in PATH.finditer(body):
        paths.append(m.group(1) + m.group(2))
    for p in paths:
        segs = [s for s in p.split("::") if s and s not in ("self", "*")]
        segs = [re.sub(r"\bas\b.*", "", s) for s in segs]
        if not segs:
            continue
        if segs[0] == "super" and not python:
            up = 0
            while segs and segs[0] == "super":
                up += 1
                segs = segs[1:]
            # `super` of a.rs and of a/mod.rs alike is a's parent module.
            target = resolve(mod[: len(mod) - up] + segs, files)
        elif segs[0] == "crate" and not python:
            target = resolve(segs[1:], files)
        elif segs[0] == "drmap" and (python or rel.startswith("src/main.rs") or rel.startswith("src/cli")):
            target = resolve(segs[1:], files)
        else:
            continue
        if target and target != rel:
            found.add(target)
    return found


def main():
    files = set()
    for top in ("src", "python/src"):
        for d, _, names in os.walk(os.path.join(ROOT, top)):
            for n in names:
                if n.endswith(".rs"):
                    files.add(os.path.relpath(os.path.join(d, n), ROOT))
    # Files that are test modules (`#[cfg(test)] mod tests;`) are tests: left out.
    for rel in sorted(files):
        with open(os.path.join(ROOT, rel), encoding="utf-8") as f:
            text = f.read()
        for m in re.finditer(r"#\[cfg\(test\)\]\s*(?:pub\s+)?mod\s+(\w+)\s*;", text):
            base = os.path.dirname(rel)
            if not rel.endswith(("mod.rs", "lib.rs", "main.rs")):
                base = rel[:-3]
            for cand in (f"{base}/{m.group(1)}.rs", f"{base}/{m.group(1)}/mod.rs"):
                files.discard(cand)
    graph = {}
    for rel in sorted(files):
        with open(os.path.join(ROOT, rel), encoding="utf-8") as f:
            graph[rel] = imports(rel, f.read(), files)
    bad, arrows = [], {}
    for rel, targets in graph.items():
        a = layer_of(rel)
        for t in sorted(targets):
            b = layer_of(t)
            arrows[(a, b)] = arrows.get((a, b), 0) + 1
            allowed = ALLOWED.get(a)
            if allowed is None or a == b or b in allowed:
                continue
            if any(rel.startswith(p) and b == layer for p, layer in EXCEPTIONS):
                continue
            bad.append(f"{rel} ({a}) imports {t} ({b})")
    # Loops: Tarjan's strongly connected components on the file graph.
    index, low, stack, on, sccs, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                sccs.append(sorted(comp))

    sys.setrecursionlimit(10000)
    for v in sorted(graph):
        if v not in index:
            visit(v)
    if "--graph" in sys.argv:
        for (a, b), n in sorted(arrows.items()):
            print(f"{a:>10} -> {b:<10} {n}")
    for line in bad:
        print("against the table:", line)
    for comp in sccs:
        print("import loop:", " ↔ ".join(comp))
    print(f"{len(files)} files, {sum(len(t) for t in graph.values())} imports: "
          f"{len(bad)} against the table, {len(sccs)} import loops")
    return 1 if bad or sccs else 0


if __name__ == "__main__":
    sys.exit(main())
