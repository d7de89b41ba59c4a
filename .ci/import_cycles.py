#!/usr/bin/env python3
"""Finds circles of module imports inside each crate of the workspace (DESIGN.md, "Code
layout", why module dependencies point one way).

For every crate under crates/ and .ci/nostd-check, each target root (the paths Cargo.toml
gives, and src/lib.rs, src/main.rs, src/bin/NAME.rs, src/bin/NAME/main.rs) is followed
through its `mod NAME;` declarations to the files of its module tree; a root in another
crate's directory (veer-assist-f32 builds veer-assist's source) is read with that crate. Each file is a node; file F depends on file G when F's own code
names an item defined in G:

- a path in code or in a `use` that goes through the crate's modules: `crate::a::b::Name`,
  `super::Name`, `self::child::Name`, `child::Name`, or `alias::Name` where `alias` is a
  module brought in by `use`;
- a name that a `use` declaration binds (`use crate::a::Name;`, `pub use`, renamed with
  `as`) counts where F's code names it outside `use` declarations; a name a glob
  (`use super::*`) brings in counts where F's code names one the glob's module provides.

The edge goes to the file that *defines* the item: a `use` or `pub use` on the way is
followed to its end, so a module that re-exports a child (`pub use child::Thing;`) is a
facade and no node of its own on that path. A `mod child;` declaration is not an edge.
So a parent that only declares and re-exports its children never closes a circle, while a
child that imports an item defined in its parent (`use super::Helper`) while the parent's
code names one of the child's items is a circle, like any other pair of files that import
each other.

Left out (text, not the compiler): `#[cfg(test)]` and `#[cfg(all(test, ...))]` items (a test
module's file too) and files marked `#![cfg(test)]`, comments, string and character literals; tests/, benches/ and examples/
are outside src/ and not read. Method calls on a value whose type comes from elsewhere
name nothing and make no edge; macros are not expanded (`$crate::` paths count where the
macro is written); `#[path]` attributes are not followed (the workspace has none).

    python3 .ci/import_cycles.py [--root DIR] [--exclude CRATE ...]
    python3 .ci/import_cycles.py --self-test

Prints each circle as the files in it and, for each edge between them, the names that tie
it (`report.rs -> work.rs: Work, assemble`). Exits 0 with none, 1 with any, 2 on bad
arguments or an unreadable crate. `--exclude` (a crate's directory name, such as
`veer-assist`) is for local use; CI scans every crate.
"""

import argparse
import os
import sys
import tempfile
import tomllib

ITEM_KEYWORDS = {"fn", "struct", "enum", "trait", "type", "const", "static", "union"}
QUALIFIERS = {"fn", "unsafe", "async", "extern"}
# Words that start a path but are not names of the crate's modules.
NOT_MODULES = {"Self", "std", "core", "alloc"}


class ScanError(Exception):
    pass


# ---------------------------------------------------------------------------- tokens


def tokenize(text):
    """Identifiers, `::` and single punctuation characters; comments, strings, character
    literals, lifetimes and numbers are dropped."""
    toks = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if c.isspace():
            i += 1
        elif text.startswith("//", i):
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
                    i += 1
        elif c == '"':
            i = skip_string(text, i + 1)
        elif c in "rbc" and raw_string_at(text, i):
            i = skip_raw_string(text, i)
        elif c in "bc" and i + 1 < n and text[i + 1] == '"':
            i = skip_string(text, i + 2)
        elif c == "b" and i + 1 < n and text[i + 1] == "'":
            i = skip_char(text, i + 1)
        elif c == "'":
            if i + 1 < n and text[i + 1] == "\\":
                i = skip_char(text, i)
            elif i + 2 < n and text[i + 2] == "'":
                i += 3
            else:  # a lifetime or a label
                i += 1
                while i < n and (text[i].isalnum() or text[i] == "_"):
                    i += 1
        elif c.isalpha() or c == "_":
            j = i
            if text.startswith("r#", i) and i + 2 < n and (text[i + 2].isalpha() or text[i + 2] == "_"):
                j = i = i + 2
            while i < n and (text[i].isalnum() or text[i] == "_"):
                i += 1
            toks.append(text[j:i])
        elif c.isdigit():
            while i < n and (text[i].isalnum() or text[i] == "_"):
                i += 1
            if i + 1 < n and text[i] == "." and text[i + 1].isdigit():
                i += 1
                while i < n and (text[i].isalnum() or text[i] == "_"):
                    i += 1
        elif text.startswith("::", i):
            toks.append("::")
            i += 2
        elif c == "$" and text.startswith("crate", i + 1):
            toks.append("crate")
            i += 6
        else:
            toks.append(c)
            i += 1
    return toks


def skip_string(text, i):
    while i < len(text):
        if text[i] == "\\":
            i += 2
        elif text[i] == '"':
            return i + 1
        else:
            i += 1
    return i


def raw_string_at(text, i):
    j = i
    if text[j] in "bc":
        j += 1
    if j >= len(text) or text[j] != "r":
        return False
    j += 1
    while j < len(text) and text[j] == "#":
        j += 1
    return j < len(text) and text[j] == '"'


def skip_raw_string(text, i):
    while text[i] != "r":
        i += 1
    i += 1
    hashes = 0
    while text[i] == "#":
        hashes, i = hashes + 1, i + 1
    end = '"' + "#" * hashes
    j = text.find(end, i + 1)
    return len(text) if j < 0 else j + len(end)


def skip_char(text, i):
    i += 1
    while i < len(text):
        if text[i] == "\\":
            i += 2
        elif text[i] == "'":
            return i + 1
        else:
            i += 1
    return i


def is_cfg_test(toks, i):
    """`#[cfg(test)]`, `#[cfg(all(test, ...))]` or the inner `#![...]` forms at i."""
    j = i + 1
    if j < len(toks) and toks[j] == "!":
        j += 1
    seq = toks[j : j + 6]
    if seq[:5] == ["[", "cfg", "(", "test", ")"] and seq[5:] == ["]"]:
        return True
    return toks[j : j + 6] == ["[", "cfg", "(", "all", "(", "test"]


def skip_attribute(toks, i):
    """Index after the attribute `#[...]` / `#![...]` starting at i."""
    j = i + 1
    if toks[j] == "!":
        j += 1
    depth = 0
    while j < len(toks):
        if toks[j] == "[":
            depth += 1
        elif toks[j] == "]":
            depth -= 1
            if depth == 0:
                return j + 1
        j += 1
    return j


def skip_item(toks, i):
    """Index after the item starting at i (its attributes first): its `;` or its block."""
    while i < len(toks) and toks[i] == "#":
        i = skip_attribute(toks, i)
    depth = 0
    while i < len(toks):
        t = toks[i]
        if t in "([":
            depth += 1
        elif t in ")]":
            depth -= 1
        elif depth == 0 and t == ";":
            return i + 1
        elif depth == 0 and t == "{":
            level = 0
            while i < len(toks):
                if toks[i] == "{":
                    level += 1
                elif toks[i] == "}":
                    level -= 1
                    if level == 0:
                        return i + 1
                i += 1
            return i
        i += 1
    return i


def strip_cfg_test(toks):
    """The tokens without `#[cfg(test)]` items; None for a `#![cfg(test)]` file."""
    out, i = [], 0
    while i < len(toks):
        if toks[i] == "#" and is_cfg_test(toks, i):
            if toks[i + 1] == "!":
                return None
            i = skip_item(toks, i)
        else:
            out.append(toks[i])
            i += 1
    return out


# ---------------------------------------------------------------------------- modules


class Module:
    def __init__(self, key, file, parent):
        self.key = key  # names from the crate root
        self.file = file  # the file that holds it (an inline module shares its file's)
        self.parent = parent
        self.children = {}  # name -> key
        self.defs = set()
        self.binds = {}  # name -> (segments, scope key), module-level `use`
        self.globs = []  # (segments, scope key)


class Crate:
    """One target's module tree and what each file names."""

    def __init__(self, root_file):
        self.modules = {}
        self.files = []  # in the order read
        self.src = os.path.dirname(root_file)
        # Per file: references as (scope key, segments, name-for-binding-or-None).
        self.refs = {}
        self.used = {}  # per file: names its code writes, outside `use`, not after `::`/`.`
        self.load(root_file, (), None, os.path.dirname(root_file), is_root=True)

    def load(self, path, key, parent, mod_dir, is_root):
        try:
            with open(path, encoding="utf-8") as f:
                text = f.read()
        except OSError as e:
            raise ScanError(f"{path}: {e.strerror}") from None
        toks = strip_cfg_test(tokenize(text))
        if toks is None:
            return False
        self.files.append(path)
        self.refs[path] = []
        module = Module(key, path, parent)
        self.modules[key] = module
        if parent is not None:
            self.modules[parent].children[key[-1]] = key
        base = os.path.splitext(os.path.basename(path))[0]
        if not is_root and base != "mod":
            mod_dir = os.path.join(mod_dir, base)
        self.parse(toks, path, key, mod_dir)
        return True

    def parse(self, toks, path, key, mod_dir):
        # Each open brace records whether it opened an inline module.
        scopes = [(key, mod_dir)]
        braces = []
        used = set()
        i = 0
        while i < len(toks):
            t = toks[i]
            scope_key, scope_dir = scopes[-1]
            module = self.modules[scope_key]
            at_module_level = all(b == "mod" for b in braces)
            if t == "{":
                braces.append("block")
                i += 1
            elif t == "}":
                if braces and braces.pop() == "mod":
                    scopes.pop()
                i += 1
            elif t == "#":
                i = skip_attribute(toks, i)
            elif t == "mod" and i + 2 < len(toks) and is_ident(toks[i + 1]) and toks[i + 2] in ";{":
                name = toks[i + 1]
                child = scope_key + (name,)
                if toks[i + 2] == ";":
                    self.load_child(scope_dir, name, child, scope_key)
                    i += 3
                else:
                    inline = Module(child, path, scope_key)
                    self.modules[child] = inline
                    module.children[name] = child
                    scopes.append((child, os.path.join(scope_dir, name)))
                    braces.append("mod")
                    i += 3
            elif t == "use":
                j = i + 1
                if j < len(toks) and toks[j] == "::":
                    j += 1  # a global path: an extern crate
                    end = index_of(toks, ";", j)
                    i = end + 1
                    continue
                bindings, j = parse_use_tree(toks, j, [])
                for segs, bind in bindings:
                    if bind == "*":
                        if at_module_level:
                            module.globs.append((segs, scope_key))
                        self.refs[path].append((scope_key, segs, "*"))
                    else:
                        if at_module_level:
                            module.binds[bind] = (segs, scope_key)
                        self.refs[path].append((scope_key, segs, bind))
                i = j + 1
            elif at_module_level and t in ITEM_KEYWORDS and i + 1 < len(toks) and is_ident(toks[i + 1]):
                if toks[i + 1] in QUALIFIERS:  # `const fn`, `const unsafe fn`
                    i += 1
                    continue
                module.defs.add(toks[i + 1])
                i += 2
            elif at_module_level and t == "macro_rules" and toks[i + 1 : i + 2] == ["!"]:
                if i + 2 < len(toks) and is_ident(toks[i + 2]):
                    module.defs.add(toks[i + 2])
                i += 3
            elif is_ident(t) and (i == 0 or toks[i - 1] not in ("::", ".")):
                if i + 1 < len(toks) and toks[i + 1] == "::":
                    segs, j = read_path(toks, i)
                    self.refs[path].append((scope_key, segs, None))
                    used.add(t)
                    i = j
                else:
                    used.add(t)
                    i += 1
            else:
                i += 1
        self.used[path] = used

    def load_child(self, mod_dir, name, key, parent):
        for cand in (os.path.join(mod_dir, name + ".rs"), os.path.join(mod_dir, name, "mod.rs")):
            if os.path.isfile(cand):
                self.load(cand, key, parent, os.path.dirname(cand), is_root=False)
                return
        raise ScanError(f"{os.path.join(mod_dir, name)}.rs: `mod {name};` has no file")

    # ------------------------------------------------------------------ resolution

    def start(self, scope_key, segs):
        """The module a path starts from and the segments after it; None if extern."""
        first = segs[0]
        if first == "crate":
            return (), segs[1:]
        if first == "self":
            return scope_key, segs[1:]
        if first == "super":
            key, k = scope_key, 0
            while k < len(segs) and segs[k] == "super":
                if not key:
                    return None
                key, k = key[:-1], k + 1
            return key, segs[k:]
        module = self.modules[scope_key]
        if first in module.children:
            return module.children[first], segs[1:]
        if first in module.binds and first not in NOT_MODULES:
            target = self.resolve_module_path(*module.binds[first], set())
            if target is not None:
                return target, segs[1:]
        return None

    def resolve_module_path(self, segs, scope_key, seen):
        """The module a `use` path names, or None if it names an item or is extern."""
        got = self.start(scope_key, segs)
        if got is None:
            return None
        key, rest = got
        for seg in rest:
            key = self.step(key, seg, seen)
            if key is None:
                return None
        return key

    def step(self, key, seg, seen):
        module = self.modules[key]
        if seg in module.children:
            return module.children[seg]
        if seg in module.binds and (key, seg) not in seen:
            seen.add((key, seg))
            return self.resolve_module_path(*module.binds[seg], seen)
        return None

    def walk(self, scope_key, segs):
        """(file, name) of the item a path names, or None (extern, or a module)."""
        got = self.start(scope_key, segs)
        if got is None:
            return None
        key, rest = got
        for seg in rest:
            if seg == "self":
                return None
            nxt = self.step(key, seg, set())
            if nxt is None:
                found = self.define(key, seg, set())
                if found == "extern":
                    return None
                return (found or self.modules[key].file, seg)
            key = nxt
        return None

    def define(self, key, name, seen):
        """The file defining `name` as seen from module `key`, "extern", or None."""
        if (key, name) in seen:
            return None
        seen.add((key, name))
        module = self.modules[key]
        if name in module.defs:
            return module.file
        if name in module.binds:
            segs, scope = module.binds[name]
            got = self.start(scope, segs)
            if got is None:
                return "extern"
            key2, rest = got
            if not rest:
                return None
            for seg in rest[:-1]:
                key2 = self.step(key2, seg, set())
                if key2 is None:
                    return None
            return self.define(key2, rest[-1], seen)
        for segs, scope in module.globs:
            target = self.resolve_module_path(segs, scope, set())
            if target is not None:
                found = self.define(target, name, seen)
                if found not in (None, "extern"):
                    return found
        return None

    def edges(self):
        """{(from file, to file): set of names}"""
        out = {}

        def add(src, dst, name):
            if dst != src:
                out.setdefault((src, dst), set()).add(name)

        for path in self.files:
            used = self.used[path]
            for scope_key, segs, bind in self.refs[path]:
                if bind is None:  # a path in code
                    got = self.walk(scope_key, segs)
                    if got:
                        add(path, *got)
                elif bind == "*":
                    target = self.resolve_module_path(segs, scope_key, set())
                    if target is None:
                        continue
                    for name in used:
                        if name in self.modules[scope_key].defs:
                            continue
                        found = self.define(target, name, set())
                        if found not in (None, "extern"):
                            add(path, found, name)
                elif bind in used:
                    if self.resolve_module_path(segs, scope_key, set()) is not None:
                        continue  # a module: its paths in code make the edges
                    got = self.walk(scope_key, segs)
                    if got:
                        add(path, *got)
        return out


def is_ident(t):
    return (t[0].isalpha() or t[0] == "_") and t not in ("as",)


def index_of(toks, t, j):
    while j < len(toks) and toks[j] != t:
        j += 1
    return j


def read_path(toks, i):
    """Segments of the path `a::b::c` at i (stopping at `<`, `{`, `*` or `!`)."""
    segs = [toks[i]]
    j = i + 1
    while j + 1 < len(toks) and toks[j] == "::" and is_ident(toks[j + 1]):
        segs.append(toks[j + 1])
        j += 2
    return segs, j


def parse_use_tree(toks, j, prefix):
    """[(segments, bound name or "*")] of the use tree at j, and the index after it."""
    out = []
    segs = list(prefix)
    while j < len(toks):
        t = toks[j]
        if t == "{":
            j += 1
            while toks[j] != "}":
                sub, j = parse_use_tree(toks, j, segs)
                out.extend(sub)
                if toks[j] == ",":
                    j += 1
            return out, j + 1
        if t == "*":
            out.append((segs, "*"))
            return out, j + 1
        if t == "::":
            j += 1
            continue
        if t in (",", "}", ";"):
            if segs:
                last = segs[-1]
                if last == "self":
                    segs = segs[:-1]
                    last = segs[-1] if segs else "self"
                out.append((segs, last))
            return out, j
        if t == "as":
            alias = toks[j + 1]
            if segs and segs[-1] == "self":
                segs = segs[:-1]
            if alias != "_":
                out.append((segs, alias))
            j += 2
            while j < len(toks) and toks[j] not in (",", "}", ";"):
                j += 1
            return out, j
        segs = segs + [t]
        j += 1
    return out, j


# ---------------------------------------------------------------------------- circles


def circles(edges):
    """Strongly connected components of more than one file, each sorted, in a fixed order."""
    graph = {}
    for a, b in edges:
        graph.setdefault(a, set()).add(b)
        graph.setdefault(b, set())
    index, low, on_stack, stack, found = {}, {}, set(), [], []
    counter = [0]

    def visit(v):
        # Iterative Tarjan, so deep trees do not hit Python's recursion limit.
        work = [(v, iter(sorted(graph[v])))]
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        while work:
            node, it = work[-1]
            advanced = False
            for w in it:
                if w not in index:
                    index[w] = low[w] = counter[0]
                    counter[0] += 1
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(sorted(graph[w]))))
                    advanced = True
                    break
                if w in on_stack:
                    low[node] = min(low[node], index[w])
            if advanced:
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                comp = []
                while True:
                    w = stack.pop()
                    on_stack.discard(w)
                    comp.append(w)
                    if w == node:
                        break
                if len(comp) > 1:
                    found.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(found)


def target_roots(crate_dir):
    """(label, root file) of the crate's library and binaries: those Cargo.toml names, and
    src/lib.rs, src/main.rs and src/bin/ as cargo finds them. A root outside the crate's
    directory (veer-assist-f32 builds veer-assist's source) is read with the crate it is in.
    """
    try:
        with open(os.path.join(crate_dir, "Cargo.toml"), "rb") as f:
            manifest = tomllib.load(f)
    except (OSError, tomllib.TOMLDecodeError) as e:
        raise ScanError(f"{os.path.join(crate_dir, 'Cargo.toml')}: {e}") from None
    src = os.path.join(crate_dir, "src")
    found = []
    lib = manifest.get("lib", {}).get("path", "src/lib.rs")
    found.append(("lib", os.path.join(crate_dir, lib)))
    for b in manifest.get("bin", []):
        if "path" in b:
            found.append(("bin " + b.get("name", "?"), os.path.join(crate_dir, b["path"])))
    found.append(("bin", os.path.join(src, "main.rs")))
    bin_dir = os.path.join(src, "bin")
    if os.path.isdir(bin_dir):
        for name in sorted(os.listdir(bin_dir)):
            p = os.path.join(bin_dir, name)
            if name.endswith(".rs"):
                found.append(("bin " + name[:-3], p))
            elif os.path.isfile(os.path.join(p, "main.rs")):
                found.append(("bin " + name, os.path.join(p, "main.rs")))
    roots, seen = [], set()
    inside = os.path.realpath(crate_dir) + os.sep
    for label, path in found:
        real = os.path.realpath(path)
        if real in seen or not os.path.isfile(real) or not real.startswith(inside):
            continue
        seen.add(real)
        roots.append((label, os.path.normpath(path)))
    return roots


def crate_dirs(root, exclude):
    dirs = []
    crates = os.path.join(root, "crates")
    if os.path.isdir(crates):
        for name in sorted(os.listdir(crates)):
            if name not in exclude and os.path.isfile(os.path.join(crates, name, "Cargo.toml")):
                dirs.append(os.path.join("crates", name))
    for extra in (".ci/nostd-check",):
        if os.path.basename(extra) not in exclude and os.path.isfile(os.path.join(root, extra, "Cargo.toml")):
            dirs.append(extra)
    return dirs


def scan(root, exclude=()):
    """[(crate dir, target, [circle lines])] for every target with a circle, and the
    number of targets read."""
    findings, targets = [], 0
    for rel in crate_dirs(root, set(exclude)):
        for label, root_file in target_roots(os.path.join(root, rel)):
            targets += 1
            crate = Crate(root_file)
            edges = crate.edges()
            for comp in circles(edges):
                members = set(comp)
                lines = []
                for (a, b), names in sorted(edges.items()):
                    if a in members and b in members:
                        lines.append(
                            f"{os.path.relpath(a, crate.src)} -> {os.path.relpath(b, crate.src)}: "
                            + ", ".join(sorted(names))
                        )
                findings.append((rel, label, lines))
    return findings, targets


# ---------------------------------------------------------------------------- self-test

SELF_TEST_TREE = {
    "crates/ring/Cargo.toml": "[package]\nname = \"ring\"\n",
    "crates/ring/src/lib.rs": "pub mod a;\npub mod b;\npub mod p;\npub mod q;\npub mod t;\n",
    # a.rs and b.rs import each other: one by `use`, one by a path in code.
    "crates/ring/src/a.rs": "use crate::b::Bee;\npub struct Ay;\npub fn f(_: Bee) {}\n",
    "crates/ring/src/b.rs": (
        "pub struct Bee;\n"
        "pub fn g() -> crate::a::Ay { crate::a::Ay }\n"
        "// crate::t::Tee in a comment and \"crate::t::Tee\" in a string are no edges\n"
        "pub const S: &str = \"crate::t::Tee\";\n"
        "#[cfg(test)]\nmod tests {\n    use crate::t::Tee;\n    fn t() -> Tee { Tee }\n}\n"
    ),
    # A child imports from its parent, and the parent's code names the child's item.
    "crates/ring/src/p.rs": "mod c;\npub struct Top;\npub fn h() { c::helper() }\n",
    "crates/ring/src/p/c.rs": "use super::Top;\npub fn helper() { let _ = Top; }\n",
    # A facade: q.rs re-exports its children and names x.rs's item; x.rs reaches y.rs
    # through q.rs's re-export, which makes x.rs -> y.rs, not x.rs -> q.rs: no circle.
    "crates/ring/src/q.rs": (
        "mod x;\nmod y;\npub use x::Ex;\npub use y::Why;\npub fn make() -> Ex { Ex(Why) }\n"
    ),
    "crates/ring/src/q/x.rs": "use super::Why;\npub struct Ex(pub Why);\n",
    "crates/ring/src/q/y.rs": "pub struct Why;\n",
    # t.rs names b.rs; b.rs names t.rs only in its tests, comments and strings: no circle.
    "crates/ring/src/t.rs": "pub struct Tee;\npub fn k() { crate::b::g(); }\n",
    # Three files in a ring, one edge through `super::` from a sibling.
    "crates/tri/Cargo.toml": "[package]\nname = \"tri\"\n",
    "crates/tri/src/lib.rs": "mod x;\nmod y;\nmod z;\n",
    "crates/tri/src/x.rs": "use crate::y::Y;\npub struct X(Y);\n",
    "crates/tri/src/y.rs": "pub struct Y(pub crate::z::Z);\n",
    "crates/tri/src/z.rs": "use super::x::X;\npub struct Z(Box<X>);\n",
    "crates/flat/Cargo.toml": "[package]\nname = \"flat\"\n",
    "crates/flat/src/lib.rs": "mod one;\nmod two;\npub use one::*;\n",
    "crates/flat/src/one.rs": "use crate::two::Two;\npub struct One(Two);\n",
    "crates/flat/src/two.rs": "pub struct Two;\n#[cfg(test)]\nmod tests { use crate::one::One; }\n",
}

SELF_TEST_EXPECT = [
    ("crates/ring", "lib", ["a.rs -> b.rs: Bee", "b.rs -> a.rs: Ay"]),
    ("crates/ring", "lib", ["p.rs -> p/c.rs: helper", "p/c.rs -> p.rs: Top"]),
    ("crates/tri", "lib", ["x.rs -> y.rs: Y", "y.rs -> z.rs: Z", "z.rs -> x.rs: X"]),
]


def self_test():
    with tempfile.TemporaryDirectory() as tmp:
        for rel, text in SELF_TEST_TREE.items():
            path = os.path.join(tmp, rel)
            os.makedirs(os.path.dirname(path), exist_ok=True)
            with open(path, "w", encoding="utf-8") as f:
                f.write(text)
        got, targets = scan(tmp)
        assert targets == 3, targets
        assert got == SELF_TEST_EXPECT, f"found {got}"
        got, _ = scan(tmp, exclude=["ring", "tri"])
        assert got == [], f"found {got} with ring and tri excluded"
    print(f"import_cycles self-test: the {len(SELF_TEST_EXPECT)} planted circles found, none elsewhere")
    return 0


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--root", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
    ap.add_argument("--exclude", action="append", default=[], metavar="CRATE",
                    help="skip a crate by its directory name (local use only)")
    ap.add_argument("--self-test", action="store_true", help="check this script on a planted tree")
    args = ap.parse_args()
    if args.self_test:
        return self_test()
    root = os.path.normpath(args.root)
    try:
        findings, targets = scan(root, args.exclude)
    except ScanError as e:
        print(f"import_cycles: {e}", file=sys.stderr)
        return 2
    if targets == 0:
        print(f"import_cycles: no crate under {root}", file=sys.stderr)
        return 2
    for rel, label, lines in findings:
        print(f"{rel} ({label}): import circle")
        for line in lines:
            print(f"  {line}")
    if findings:
        print(f"{len(findings)} import circle(s); move what the files share into a module "
              "below both (DESIGN.md)", file=sys.stderr)
        return 1
    print(f"import_cycles: no circle in {targets} targets")
    return 0


if __name__ == "__main__":
    sys.exit(main())
