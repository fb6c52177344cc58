#!/usr/bin/env python3
"""The architecture gate (issue 13), run by .ci/run: the import graph of src/'s files (use crate::,
super:: and self:: paths, inline crate:: paths; a module's own children are part of it), and the
rules it must keep. Fails (exit 1), naming each offence, on a circle of files, an import from
render/ or gpu/ into reference/ (the oracle), an import from scene/ into render/, reference/ or
shading/, or a file in src/ over 600 lines. Usage: check-architecture.py [SRC_DIR]"""
import os, re, sys
from collections import defaultdict
src = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), '..', 'src')
mods = {}  # module path tuple -> file
for root, _, files in os.walk(src):
    for f in files:
        if not f.endswith('.rs'): continue
        p = os.path.join(root, f); rel = os.path.relpath(p, src)[:-3].split(os.sep)
        # The binaries (main.rs and its cli/, bin/) are not modules of the library.
        if rel[0] in ('bin', 'cli') or rel == ['main']: continue
        if rel[-1] in ('mod', 'lib'): rel = rel[:-1]
        mods[tuple(rel)] = p
def resolve(path):
    # longest prefix that is a module
    for n in range(len(path), 0, -1):
        if tuple(path[:n]) in mods: return tuple(path[:n])
    return None
graph = defaultdict(set)
for mod, f in mods.items():
    text = open(f).read()
    text = re.sub(r'//.*', '', text)
    # strip #[cfg(test)] mod tests { ... } roughly: ignore after '#[cfg(test)]\nmod tests'
    i = text.find('#[cfg(test)]\nmod tests')
    if i >= 0: text = text[:i]
    is_dir = f.endswith('mod.rs') or f.endswith('lib.rs')
    here = list(mod) if is_dir else list(mod[:-1])
    for m in re.finditer(r'\b(crate|super|self)((?:::\{?[A-Za-z_][A-Za-z0-9_]*)+)', text):
        head, rest = m.group(1), [x.strip('{') for x in m.group(2).split('::')[1:]]
        if head == 'crate': base = []
        elif head == 'self': base = list(mod)
        else: base = list(mod[:-1])
        # handle nested super::super
        while rest and rest[0] == 'super':
            base = base[:-1]; rest = rest[1:]
        target = resolve(base + rest)
        if target and target != mod and target != ():
            graph[mod].add(target)
    # use lists: use crate::render::{a, b}
    for m in re.finditer(r'use (crate|super)::((?:[a-z_]+::)*)\{([^}]*)\}', text):
        head, prefix, items = m.group(1), m.group(2), m.group(3)
        base = [] if head == 'crate' else list(mod[:-1])
        pre = [x for x in prefix.split('::') if x]
        for it in items.split(','):
            it = it.strip().split('::')[0].split(' ')[0]
            if not it: continue
            target = resolve(base + pre + [it])
            if target and target != mod and target != ():
                graph[mod].add(target)
# Tarjan
index = {}; low = {}; stack = []; on = set(); sccs = []; c = [0]
sys.setrecursionlimit(10000)
def strong(v):
    index[v] = low[v] = c[0]; c[0] += 1; stack.append(v); on.add(v)
    for w in graph[v]:
        if w not in index: strong(w); low[v] = min(low[v], low[w])
        elif w in on: low[v] = min(low[v], index[w])
    if low[v] == index[v]:
        comp = []
        while True:
            w = stack.pop(); on.discard(w); comp.append(w)
            if w == v: break
        if len(comp) > 1: sccs.append(comp)
for v in list(mods): 
    if v not in index: strong(v)
print(f"{len(sccs)} circles of files")
for comp in sccs: print("  ", " <-> ".join("::".join(x) for x in sorted(comp)))
def count(fr, to):
    return sorted(("::".join(a), "::".join(b)) for a in graph for b in graph[a] if a[:1] == (fr,) and b[:1] == (to,))
failures = len(sccs)
for fr, to in [("render","reference"),("gpu","reference"),("scene","render"),("scene","reference"),("scene","shading")]:
    e = count(fr, to); print(f"{fr} -> {to}: {len(e)}", e)
    failures += len(e)
MAX_LINES = 600
for root, _, files in os.walk(src):
    for f in sorted(files):
        if f.endswith('.rs'):
            p = os.path.join(root, f)
            lines = sum(1 for _ in open(p))
            if lines > MAX_LINES:
                print(f"{os.path.relpath(p, src)}: {lines} lines, over the limit of {MAX_LINES}")
                failures += 1
if failures:
    print(f"check-architecture: {failures} offence(s)", file=sys.stderr)
    sys.exit(1)
print("check-architecture: ok")
