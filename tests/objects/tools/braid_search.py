#!/usr/bin/env regina-python
"""Dev tool (not part of the build): braid words for the knot catalogue.

Closes a braid word into a PD code (KnotTheory / Regina convention: X[a,b,c,d] with a
the incoming under-strand, then counterclockwise; strands run upward, sigma_i > 0 is a
positive crossing with the strand from position i passing over), lets Regina compute
the Jones polynomial, and either
  verify: checks each catalogue braid word against tests/data/knots/reference.json
          (and 9_33 against Regina's knot census entry 9ah_38), or
  search: enumerates 3- and 4-strand words of a given length whose closure is a knot
          with a target Jones polynomial (either chirality).
Run: regina-python tests/objects/tools/braid_search.py verify
     regina-python tests/objects/tools/braid_search.py search 9ah_38 4 9
"""
import itertools
import json
import os
import sys

import regina

REFERENCE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "data", "knots", "reference.json")

CATALOGUE = {  # keep in step with plugins/shared/knot_curves.cpp
    "3_1": (2, [1, 1, 1]),
    "4_1": (3, [1, -2, 1, -2]),
    "5_1": (2, [1, 1, 1, 1, 1]),
    "5_2": (3, [1, 1, 1, 2, -1, 2]),
    "6_1": (4, [1, 1, 2, -1, -3, 2, -3]),
    "6_2": (3, [1, 1, 1, -2, 1, -2]),
    "6_3": (3, [1, 1, -2, 1, -2, -2]),
    "7_1": (2, [1, 1, 1, 1, 1, 1, 1]),
    "8_18": (3, [1, -2, 1, -2, 1, -2, 1, -2]),
    "8_19": (3, [1, 2, 1, 2, 1, 2, 1, 2]),
}

NINE_33 = (4, [2, 2, -1, 2, -1, -3, 2, -1, -3])  # from: search 9ah_38 4 9 (mirrored)

LINKS = [
    ("hopf", (2, [1, 1]), regina.ExampleLink.hopf()),
    ("whitehead", (3, [1, -2, 1, -2, -2]), regina.ExampleLink.whitehead()),
    ("borromean", (3, [1, -2, 1, -2, 1, -2]), regina.ExampleLink.borromean()),
]


def braid_pd(n, word):
    pos = list(range(1, n + 1))  # label of the edge currently at each position
    nxt = n + 1
    xs = []
    for g in word:
        i = abs(g) - 1  # positions i, i+1 (0-based)
        left_in, right_in = pos[i], pos[i + 1]
        top_left, top_right = nxt, nxt + 1
        nxt += 2
        if g > 0:  # left strand over, goes to the right
            xs.append([right_in, top_right, top_left, left_in])
        else:  # right strand over, goes to the left
            xs.append([left_in, right_in, top_right, top_left])
        pos[i], pos[i + 1] = top_left, top_right
    # Closure: the edge leaving the top at position p is the one entering at the bottom.
    sub = {pos[p]: p + 1 for p in range(n)}
    xs = [[sub.get(a, a) for a in x] for x in xs]
    # Regina wants the labels 1..2c with no gaps (strands not at any crossing drop out).
    used = sorted({a for x in xs for a in x})
    dense = {a: k + 1 for k, a in enumerate(used)}
    return [[dense[a] for a in x] for x in xs]


def components(n, word):
    perm = list(range(n))
    for g in word:
        i = abs(g) - 1
        perm[i], perm[i + 1] = perm[i + 1], perm[i]
    seen, c = set(), 0
    for s in range(n):
        if s in seen:
            continue
        c += 1
        p = s
        while p not in seen:
            seen.add(p)
            p = perm.index(p)
    return c


def jones(n, word):
    link = regina.Link.fromPD(braid_pd(n, word))
    return poly(link.jones())


def poly(j):
    return (j.minExp(), [j[i] for i in range(j.minExp(), j.maxExp() + 1)])


def mirror(p):
    lo, c = p
    return (-(lo + len(c) - 1), list(reversed(c)))


def census(label):
    t = regina.open("/usr/share/regina-normal/examples/knot-census.rga")
    stack = [t]
    while stack:
        p = stack.pop()
        ch = p.firstChild()
        while ch:
            if ch.label().startswith(label + " "):
                return ch
            stack.append(ch)
            ch = ch.nextSibling()
    raise KeyError(label)


def verify():
    ref = json.load(open(REFERENCE))["knots"]
    ok = True
    for name, (n, word) in CATALOGUE.items():
        j = jones(n, word)
        r = ref[name]["jones_x"]
        want = (r["min_power"], r["coeffs"])
        tag = "same" if j == want else ("mirror" if j == mirror(want) else "WRONG")
        ok &= tag != "WRONG"
        print(f"{name}: n={n} word={word} jones={j} reference={tag}")
    j = jones(*NINE_33)
    want = poly(census("9ah_38").jones())
    tag = "same" if j == want else ("mirror" if j == mirror(want) else "WRONG")
    ok &= tag != "WRONG"
    print(f"9_33: word={NINE_33} jones={j} census 9ah_38={tag}")
    for name, (n, word), ex in LINKS:
        j = jones(n, word)
        want = poly(ex.jones())
        tag = "same" if j == want else ("mirror" if j == mirror(want) else "WRONG")
        ok &= tag != "WRONG"
        print(f"{name}: n={n} word={word} components={components(n, word)} jones={j} regina={tag}")
    return ok


def search(label, n, length):
    target = poly(census(label).jones())
    found = 0
    gens = [g for k in range(1, n) for g in (k, -k)]
    for word in itertools.product(gens, repeat=length):
        if any(word[k] == -word[(k + 1) % length] for k in range(length)):
            continue
        if len({abs(g) for g in word}) != n - 1:
            continue
        if min(word[k:] + word[:k] for k in range(length)) != word:
            continue  # one representative per cyclic rotation
        if components(n, word) != 1:
            continue
        j = jones(n, list(word))
        if j == target or j == mirror(target):
            print(label, n, list(word), "same" if j == target else "mirror", flush=True)
            found += 1
            if found >= 5:
                return
    print("done", label, n, length, "found", found, flush=True)


if __name__ == "__main__":
    if sys.argv[1] == "verify":
        sys.exit(0 if verify() else 1)
    search(sys.argv[2], int(sys.argv[3]), int(sys.argv[4]))
