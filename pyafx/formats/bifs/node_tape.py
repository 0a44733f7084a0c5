"""Whole BIFS node trees decoded by one compiled walk, then built into nodes in bulk.

A scene of many small nodes spends its time in per-node Python work, not in the bits
(docs/bifs.md, "Speed, many small nodes"). :func:`fast_node` decodes a node and all it
holds in one numba kernel driven by table arrays derived from :mod:`.tables`, which
writes a flat *tape*: the nodes (type, node id, DEF name), the field values each sets
(owner, field, offsets into pools of 32/64-bit words, bits, strings and child lists)
and the USEs. :func:`build` turns the tape into :class:`~pyafx.scene.node.Node`\\ s
with :func:`~pyafx.scene.node.trusted_nodes` (values are produced in canonical form,
so nothing is converted twice).

The kernel does not change the decoder's state. Anything it does not handle — a
PROTO instance, a Script or QuantizationParameter node, a quantised or exotic field
(command buffers, images, attribute references), a field pyafx does not declare,
nesting past the limit, or any coding error — makes it give up, and the decoder's
Python path (the slow twin, :meth:`BifsDecoder._node`) decodes that node from the same
bit position, trying the kernel again on each node it holds. The decoder calls the
kernel only with no QuantizationParameter active and outside PROTO bodies, and, while
numba is not loaded yet, only for payloads of :data:`SMALL_WALK_BITS` or more.

Examples
--------
>>> import numba  # (a payload this small is walked in Python until numba is loaded)
>>> from pyafx.formats.bifs.descriptors import BifsConfig
>>> from pyafx.formats.bifs.bits import BitReader
>>> from pyafx.formats.bifs.decoder import BifsDecoder
>>> d = BifsDecoder(BifsConfig(), "demo")
>>> d.r = BitReader(bytes([0b00001000, 0b10000000]), "demo")  # a Box, no field coded
>>> fast_node(d, "SFGeometryNode", 200).type_name
'Box'
"""

from __future__ import annotations

from functools import cache

import numpy as np

from pyafx.base.gc_pause import collector_paused
from pyafx.base.numba_cache import njit, numba_loaded
from pyafx.formats.bifs.tables import LAST_VERSION, coding, ndt_bits, node_name
from pyafx.scene.fields import FIELD_TYPES
from pyafx.scene.node import NODE_TYPES, trusted_nodes, trusted_values
from pyafx.scene.nodes import mpeg4_generated as gen

#: What :func:`fast_node` returns when the kernel gave up (the Python path decodes).
SLOW = object()
#: Node trees in fewer bits than this are walked in Python while numba is not loaded yet:
#: the Python walk takes ~2 µs a byte, importing numba and loading the kernel ~1 s, so
#: a small MP4 (``pyafx info``) decodes in a fraction of that second.
SMALL_WALK_BITS = 8 * 64 * 1024

# Value kinds of the tables (0: not handled, the kernel gives up on such a field).
K_BOOL, K_INT, K_FLOAT, K_TIME, K_STRING, K_URL, K_NODE = 1, 2, 3, 4, 5, 6, 7
_KIND = {"SFBool": K_BOOL, "SFInt32": K_INT, "SFTime": K_TIME, "SFString": K_STRING, "SFURL": K_URL,
         "SFFloat": K_FLOAT, "SFVec2f": K_FLOAT, "SFVec3f": K_FLOAT, "SFVec4f": K_FLOAT, "SFColor": K_FLOAT,
         "SFRotation": K_FLOAT}
#: Node types whose decoding changes decoder state (QP, Script interfaces): Python only.
_PYTHON_ONLY = ("Script", "QuantizationParameter")


class Tables:
    """The coding tables of :mod:`.tables` as arrays for the kernel, plus the Python
    side of each field (name, width) for :func:`build`."""

    def __init__(self):
        names = list(gen.NODES)
        self.type_id = {n: i for i, n in enumerate(names)}
        ndts = list(dict.fromkeys(["SFTopNode", "SFWorldNode", *(d for d, _ in gen.NDT_NODES),
                                   *(f.ndt for n in names for f in coding(n).fields if f.is_node)]))
        self.ndt_id = {d: i for i, d in enumerate(ndts)}
        nv = LAST_VERSION + 1
        self.ndt_bits = np.zeros(len(ndts) * nv, np.int64)
        self.code_base = np.zeros(len(ndts) * nv, np.int64)
        codes: list[int] = []
        for d, di in self.ndt_id.items():
            for v in range(1, nv):
                b = ndt_bits(d, v)
                self.ndt_bits[di * nv + v] = b
                self.code_base[di * nv + v] = len(codes)
                for code in range(1 << b):
                    n = node_name(d, v, code) if code else None
                    codes.append(self.type_id.get(n, -1))
        self.code_tab = np.array(codes, np.int64)
        self.decls = [NODE_TYPES.get(n) for n in names]
        t_ok, t_ndef, t_bits, t_base = [], [], [], []
        f_kind, f_width, f_multi, f_ndt = [], [], [], []
        self.f_name: list[str] = []
        for n, decl in zip(names, self.decls):
            c = coding(n)
            t_ok.append(decl is not None and n not in _PYTHON_ONLY)
            t_ndef.append(len(c.def_fields))
            t_bits.append(c.def_bits)
            t_base.append(len(f_kind))
            for f in c.def_fields:
                fd = decl.fields.get(f.name) if decl is not None else None
                if f.is_node:
                    ok = fd is not None and fd.type.kind == "node" and fd.type.multi == f.multi
                    kind = K_NODE
                else:
                    want = {"SFURL": "SFString", "MFURL": "MFString"}.get(f.type, f.type)
                    ok = fd is not None and fd.type.name == want
                    kind = _KIND.get(f.sf, 0)
                ok = ok and not fd.is_event
                f_kind.append(kind if ok else 0)
                f_width.append(FIELD_TYPES[f.sf].width if f.sf in FIELD_TYPES else 1)   # numbers per value
                f_multi.append(f.multi)
                f_ndt.append(self.ndt_id[f.ndt] if f.is_node else -1)
                self.f_name.append(f.name)
        self.t_ok = np.array(t_ok, np.int64)
        self.t_ndef = np.array(t_ndef, np.int64)
        self.t_bits = np.array(t_bits, np.int64)
        self.t_base = np.array(t_base, np.int64)
        self.f_kind = np.array(f_kind, np.int64)
        self.f_width = np.array(f_width, np.int64)
        self.f_multi = np.array(f_multi, np.int64)
        self.f_ndt = np.array(f_ndt, np.int64)
        self.mesh_type = self.type_id["IndexedFaceSet"]
        parts = [getattr(self, name) for name in _TABLES]
        self.offsets = np.cumsum([0] + [len(x) for x in parts[:-1]]).tolist()
        self.tab = np.concatenate(parts).astype(np.int64)
        self.f_names = np.array(self.f_name, object)


@cache
def tables() -> Tables:
    """The tables, built once per process.

    Examples
    --------
    >>> tb = tables()
    >>> box = tb.type_id["Box"]
    >>> int(tb.t_ndef[box]), tb.f_name[tb.t_base[box]]
    (1, 'size')
    """
    return Tables()


# ----------------------------------------------------------------------- kernel
@njit(cache=True)
def _bit(buf, pos):  # pragma: no cover - compiled
    """The bit at ``pos`` (the caller checked the end)."""
    return (np.int64(buf[pos >> 3]) >> (7 - (pos & 7))) & 1


@njit(cache=True)
def _read(buf, pos, n):  # pragma: no cover - compiled
    """``n`` ≤ 57 bits at ``pos`` (the caller checked the end)."""
    if n == 0:
        return 0
    first = pos >> 3
    last = (pos + n - 1) >> 3
    acc = 0
    for b in range(first, last + 1):
        acc = (acc << 8) | np.int64(buf[b])
    acc >>= (last + 1) * 8 - (pos + n)
    return acc & ((1 << n) - 1)


#: The tape arrays, in the order :func:`_walk` takes them: name, dtype, columns, and
#: whether the decoder keeps it for its next call (the others hold values the nodes
#: keep views of: they are new each call).
_POOLS = (("nod", np.int64, 6, True), ("rec", np.int64, 4, True), ("w32", np.uint32, 0, False),
          ("w64", np.uint64, 0, False), ("b8", np.uint8, 0, False), ("by", np.uint8, 0, True),
          ("srec", np.int64, 2, True), ("ch", np.int64, 0, True), ("use", np.int64, 2, True),
          ("defs", np.int64, 0, True), ("cst", np.int64, 0, True), ("orec", np.int64, 4, True))


def _start_rows(bits: int) -> list[int]:
    """Rows of each tape array to start with for a payload of ``bits`` bits: a guess
    from the payload's size, capped (the kernel asks for more when an array is full)."""
    cap = 1 << 16
    return [min(n, cap) for n in (bits // 48, bits // 32, bits // 32, bits // 64, bits, bits // 8,
                                  bits // 64, bits // 64, bits // 256, bits // 256, bits // 64, bits // 32)]


def _bound_rows(bits: int) -> list[int | None]:
    """The most rows each tape array can need for ``bits`` bits where that is known:
    a 32/64-bit word per 32/64 bits, a byte per 8, a flag per bit. A full word or byte
    array grows to it at once (a retry re-walks what was decoded: one is enough)."""
    return [None, None, bits // 32 + 1, bits // 64 + 1, bits + 1, bits // 8 + 1, None, None, None, None, None,
            None]


#: The table arrays packed into one (their offsets follow the settings in ``cfg``).
_TABLES = ("ndt_bits", "code_base", "code_tab", "t_ok", "t_ndef", "t_bits", "t_base", "f_kind", "f_width",
           "f_multi", "f_ndt")


@njit(cache=True)
def _walk(buf, pos, end, root, cfg, tab, nod, rec, w32, w64, b8, by, srec, ch, use, defs, cst, orec,
          fr):  # pragma: no cover - compiled
    """Decode one node of NDT ``root`` at bit ``pos`` into the tape arrays (see
    :func:`fast_node`).

    ``cfg``: node id bits, useNames, predictive MF, nesting left, the node type that
    is refused (IndexedFaceSet under 3D mesh coding, else -1), the last BIFS version,
    then the offsets in ``tab`` of the tables (:data:`_TABLES`). Returns
    ``[status, pos, root ref, pool, rows needed, counts...]`` (the record count is that
    of ``orec``, each node's records together in the order the nodes end): status 1 done, 0 give
    up, 2 the tape array ``pool`` (:data:`_POOLS`) needs ``rows needed`` rows.
    """
    id_bits, use_names, pred, max_depth, refused, last_v = cfg[0], cfg[1], cfg[2], cfg[3], cfg[4], cfg[5]
    o_nb, o_cb, o_ct, o_ok, o_nf, o_tb, o_base, o_kind, o_width, o_multi, o_ndt = (
        cfg[6], cfg[7], cfg[8], cfg[9], cfg[10], cfg[11], cfg[12], cfg[13], cfg[14], cfg[15], cfg[16])
    nv = last_v + 1
    nn = nr = n32 = n64 = nb8 = nby = ns = nch = nu = nd = no = 0
    ncs = 0
    sp = 0
    depth = 0
    want = root
    result = -1
    res = np.zeros(15, np.int64)        # the answer (status 0: give up)
    while True:
        ref = -3        # a node value to hand to the top frame (-3: none yet)
        if want >= 0:
            ndt = want
            want = -1
            if pos >= end:
                return res
            reused = _bit(buf, pos)
            pos += 1
            if reused:
                if pos + id_bits > end:
                    return res
                nid = 1 + _read(buf, pos, id_bits)
                pos += id_bits
                if nid == 1 << id_bits:
                    ref = -1
                else:
                    if nu + 1 > use.shape[0]:
                        res[0], res[3], res[4] = 2, 8, nu + 1
                        return res
                    use[nu, 0] = nid
                    use[nu, 1] = nd
                    ref = -2 - nu
                    nu += 1
            else:
                v = 1
                code = 0
                while True:
                    nb = tab[o_nb + ndt * nv + v]
                    if pos + nb > end:
                        return res
                    code = _read(buf, pos, nb)
                    pos += nb
                    if code:
                        break
                    v += 1
                    if v > last_v:
                        return res
                if v == 2 and code == 1:
                    return res                 # a PROTO instance
                t = tab[o_ct + tab[o_cb + ndt * nv + v] + code]
                if t < 0 or t == refused or not tab[o_ok + t] or pos >= end:
                    return res
                nid = 0
                noff = nlen = 0
                upd = _bit(buf, pos)
                pos += 1
                if upd:
                    if id_bits == 0 or pos + id_bits > end:
                        return res
                    nid = 1 + _read(buf, pos, id_bits)
                    pos += id_bits
                    if use_names:
                        noff = nby
                        while True:
                            if pos + 8 > end:
                                return res
                            c = _read(buf, pos, 8)
                            pos += 8
                            if c == 0:
                                break
                            if nby + 1 > by.shape[0]:
                                res[0], res[3], res[4] = 2, 5, nby + 1
                                return res
                            by[nby] = c
                            nby += 1
                        nlen = nby - noff
                if depth >= max_depth or pos >= end:
                    return res
                if nn + 1 > nod.shape[0]:
                    res[0], res[3], res[4] = 2, 0, nn + 1
                    return res
                nod[nn, 0] = t
                nod[nn, 1] = nid
                nod[nn, 2] = noff
                nod[nn, 3] = nlen
                fr[sp, 0] = 0
                fr[sp, 1] = nn
                fr[sp, 2] = _bit(buf, pos)      # MaskAccess
                fr[sp, 3] = 0
                fr[sp, 4] = -1
                fr[sp, 5] = nr          # its records start here on the record stack
                pos += 1
                sp += 1
                depth += 1
                nn += 1
                continue
        elif sp == 0:
            break
        else:
            top = sp - 1
            if fr[top, 0] == 1:         # a node list: the next child, or its end
                if fr[top, 2] < 0:
                    if pos >= end:
                        return res
                    stop = _bit(buf, pos)
                    pos += 1
                else:
                    stop = 1 if fr[top, 3] == fr[top, 2] else 0
                if not stop:
                    want = fr[top, 1]
                    continue
                r = fr[top, 4]
                cnt = ncs - fr[top, 5]
                if nch + cnt > ch.shape[0]:
                    res[0], res[3], res[4] = 2, 7, nch + cnt
                    return res
                base = fr[top, 5]
                for j in range(cnt):        # (a slice assignment costs seconds of compile)
                    ch[nch + j] = cst[base + j]
                rec[r, 2] = nch
                rec[r, 3] = cnt
                nch += cnt
                ncs = fr[top, 5]
                sp -= 1
                continue
            k = fr[top, 1]
            t = nod[k, 0]
            nf = tab[o_nf + t]
            fi = -1
            if fr[top, 2]:              # mask mode: the next field whose bit is set
                i = fr[top, 3]
                while i < nf:
                    if pos >= end:
                        return res
                    b = _bit(buf, pos)
                    pos += 1
                    i += 1
                    if b:
                        fi = i - 1
                        break
                fr[top, 3] = i
            else:
                if pos >= end:
                    return res
                b = _bit(buf, pos)
                pos += 1
                if not b:
                    nb = tab[o_tb + t]
                    if pos + nb > end:
                        return res
                    fi = _read(buf, pos, nb)
                    pos += nb
                    if fi >= nf:
                        return res
            if fi < 0:                  # the node is complete: its records, together, to the tape
                base = fr[top, 5]
                cnt = nr - base
                if no + cnt > orec.shape[0]:
                    res[0], res[3], res[4] = 2, 11, no + cnt
                    return res
                for j in range(cnt):
                    for c in range(4):
                        orec[no + j, c] = rec[base + j, c]
                nod[k, 4] = no
                nod[k, 5] = cnt
                no += cnt
                nr = base
                sp -= 1
                depth -= 1
                if nod[k, 1]:
                    if nd + 1 > defs.shape[0]:
                        res[0], res[3], res[4] = 2, 9, nd + 1
                        return res
                    defs[nd] = k
                    nd += 1
                ref = k
            else:
                g = tab[o_base + t] + fi
                kind = tab[o_kind + g]
                if kind == 0:
                    return res
                if nr + 1 > rec.shape[0]:
                    res[0], res[3], res[4] = 2, 1, nr + 1
                    return res
                r = nr
                rec[r, 0] = k
                rec[r, 1] = g
                rec[r, 2] = -1
                rec[r, 3] = 1
                nr += 1
                count = 1
                if tab[o_multi + g]:
                    if pred:
                        if pos >= end:
                            return res
                        if _bit(buf, pos):
                            return res         # predictive MF coding
                        pos += 1
                    if pos + 2 > end:
                        return res
                    if _bit(buf, pos):      # reserved bit: no value
                        pos += 1
                        nr -= 1
                        continue
                    pos += 1
                    listed = _bit(buf, pos)
                    pos += 1
                    count = -1
                    if not listed:
                        if pos + 5 > end:
                            return res
                        cb = _read(buf, pos, 5)
                        pos += 5
                        if pos + cb > end:
                            return res
                        count = _read(buf, pos, cb)
                        pos += cb
                        if kind != K_NODE and count > end - pos:
                            return res
                    if kind == K_NODE:
                        fr[sp, 0] = 1
                        fr[sp, 1] = tab[o_ndt + g]
                        fr[sp, 2] = count
                        fr[sp, 3] = 0
                        fr[sp, 4] = r
                        fr[sp, 5] = ncs
                        sp += 1
                        continue
                elif kind == K_NODE:
                    fr[top, 4] = r
                    want = tab[o_ndt + g]
                    continue
                # ``count`` values (-1: a list, each after a flag) of a plain field
                width = tab[o_width + g]
                if kind == K_FLOAT or kind == K_INT:
                    rec[r, 2] = n32
                elif kind == K_TIME:
                    rec[r, 2] = n64
                elif kind == K_BOOL:
                    rec[r, 2] = nb8
                else:
                    rec[r, 2] = ns
                if count > 0 and (kind == K_FLOAT or kind == K_INT):
                    if pos + 32 * width * count > end:
                        return res
                    if n32 + width * count > w32.shape[0]:
                        res[0], res[3], res[4] = 2, 2, n32 + width * count
                        return res
                    # a vector run: one tight loop over its words (big arrays are these)
                    i = pos >> 3
                    sh = pos & 7
                    for j in range(width * count):
                        acc = ((np.int64(buf[i]) << 24) | (np.int64(buf[i + 1]) << 16)
                               | (np.int64(buf[i + 2]) << 8) | np.int64(buf[i + 3]))
                        if sh:      # byte i + 4 holds the word's last bits (it lies before ``end``)
                            acc = ((acc << sh) | (np.int64(buf[i + 4]) >> (8 - sh))) & 0xFFFFFFFF
                        w32[n32 + j] = acc
                        i += 4
                    n32 += width * count
                    pos += 32 * width * count
                    rec[r, 3] = count
                    continue
                n = 0
                while True:
                    if count < 0:
                        if pos >= end:
                            return res
                        stop = _bit(buf, pos)
                        pos += 1
                        if stop:
                            break
                    elif n == count:
                        break
                    if kind == K_FLOAT or kind == K_INT:
                        if count < 0:
                            if pos + 32 * width > end:
                                return res
                            if n32 + width > w32.shape[0]:
                                res[0], res[3], res[4] = 2, 2, n32 + width
                                return res
                        for _ in range(width):
                            w32[n32] = _read(buf, pos, 32)
                            pos += 32
                            n32 += 1
                    elif kind == K_BOOL:
                        if pos >= end:
                            return res
                        if nb8 + 1 > b8.shape[0]:
                            res[0], res[3], res[4] = 2, 4, nb8 + 1
                            return res
                        b8[nb8] = _bit(buf, pos)
                        pos += 1
                        nb8 += 1
                    elif kind == K_TIME:
                        if pos + 64 > end:
                            return res
                        if n64 + 1 > w64.shape[0]:
                            res[0], res[3], res[4] = 2, 3, n64 + 1
                            return res
                        w64[n64] = (np.uint64(_read(buf, pos, 32)) << np.uint64(32)) | np.uint64(
                            _read(buf, pos + 32, 32))
                        pos += 64
                        n64 += 1
                    else:                               # a string, or a URL
                        if ns + 1 > srec.shape[0]:
                            res[0], res[3], res[4] = 2, 6, ns + 1
                            return res
                        od = 0
                        if kind == K_URL:
                            if pos >= end:
                                return res
                            od = _bit(buf, pos)
                            pos += 1
                        if od:
                            if pos + 10 > end:
                                return res
                            srec[ns, 0] = _read(buf, pos, 10)
                            srec[ns, 1] = -1
                            pos += 10
                        else:
                            if pos + 5 > end:
                                return res
                            lb = _read(buf, pos, 5)
                            pos += 5
                            if pos + lb > end:
                                return res
                            ln = _read(buf, pos, lb)
                            pos += lb
                            if pos + 8 * ln > end:
                                return res
                            if nby + ln > by.shape[0]:
                                res[0], res[3], res[4] = 2, 5, nby + ln
                                return res
                            for j in range(ln):
                                by[nby + j] = _read(buf, pos, 8)
                                pos += 8
                            srec[ns, 0] = nby
                            srec[ns, 1] = ln
                            nby += ln
                        ns += 1
                    n += 1
                rec[r, 3] = n
                continue
        # hand ``ref`` to whoever asked for the node
        if sp == 0:
            result = ref
            break
        top = sp - 1
        if fr[top, 0] == 0:
            rec[fr[top, 4], 2] = ref
        else:
            if ref == -1 and fr[top, 2] >= 0:
                return res                 # NULL in a counted node list
            if ref != -1:
                if ncs + 1 > cst.shape[0]:
                    res[0], res[3], res[4] = 2, 10, ncs + 1
                    return res
                cst[ncs] = ref
                ncs += 1
            fr[top, 3] += 1
    res[0], res[1], res[2] = 1, pos, result
    res[5], res[6], res[7], res[8], res[9] = nn, nr, n32, n64, nb8
    res[10], res[11], res[12], res[13], res[14] = nby, ns, nch, nu, nd
    res[6] = no
    return res


# ---------------------------------------------------------------------- Python
def fast_node(dec, ndt: str, depth: int):
    """Node of NDT ``ndt`` at the reader's position of decoder ``dec``, via the kernel.

    ``depth``: how many more levels of nodes may nest. Returns the node (or None for
    NULL) with the reader moved past it and its DEFs registered, or :data:`SLOW` with
    nothing changed when the Python path must decode it.

    Examples
    --------
    >>> import numba  # (a payload this small is walked in Python until numba is loaded)
    >>> from pyafx.formats.bifs.bits import BitReader
    >>> from pyafx.formats.bifs.decoder import BifsDecoder
    >>> from pyafx.formats.bifs.descriptors import BifsConfig
    >>> d = BifsDecoder(BifsConfig(), "demo")
    >>> d.r = BitReader(bytes([0b00001000, 0b10000000]), "demo")   # a Box, no field coded
    >>> fast_node(d, "SFGeometryNode", 200).type_name, d.r.pos
    ('Box', 9)
    >>> d.r.pos = 0
    >>> fast_node(d, "SFGeometryNode", 0) is SLOW      # no nesting left: the Python path's error
    True
    """
    r = dec.r
    if r.end - r.pos < SMALL_WALK_BITS and not numba_loaded():
        return SLOW     # the Python walk is quicker than importing numba for it
    tb = tables()
    root = tb.ndt_id.get(ndt)
    if root is None:
        return SLOW
    depth = max(0, depth)
    cfg = np.array([dec.cfg.node_id_bits, dec.use_names, dec.cfg.use_predictive_mf, depth,
                    tb.mesh_type if dec.cfg.use_3d_mesh_coding else -1, LAST_VERSION, *tb.offsets], np.int64)
    buf = np.frombuffer(r.data, np.uint8)
    kept = dec.tape      # the decoder's arrays from its last call, reused
    pools = []
    for (name, dt, cols, keep), rows in zip(_POOLS, _start_rows(r.end - r.pos)):
        a = kept.get(name) if keep else None
        if a is None:
            a = np.empty((rows + 16, cols) if cols else rows + 16, dt)
        pools.append(a)
    frames = np.empty((2 * depth + 4, 6), np.int64)
    while True:
        out = _walk(buf, r.pos, r.end, root, cfg, tb.tab, *pools, frames)
        if out[0] != 2:
            break
        i, need = int(out[3]), int(out[4])      # a tape array is full: again with more room
        old = pools[i]
        rows = max(2 * len(old), need, _bound_rows(r.end - r.pos)[i] or 0)
        pools[i] = np.empty((rows,) + old.shape[1:], old.dtype)
    for (name, _, _, keep), a in zip(_POOLS, pools):
        if keep:
            kept[name] = a
    if not out[0]:
        return SLOW
    # Building makes tens of thousands of objects at once: without the collector's passes
    # over the whole heap they would trigger (half the time of a 25k-node scene).
    with collector_paused():
        node = build(dec, tb, int(out[2]), pools, out[5:].tolist())
    if node is not SLOW:
        r.pos = int(out[1])
    return node


def _text(b: bytes) -> str:
    try:
        return b.decode("utf-8")
    except UnicodeDecodeError:
        return b.decode("latin-1")


def _give_values(nodes: list, first: np.ndarray, count: np.ndarray, names: np.ndarray,
                 values: np.ndarray) -> None:
    """Node ``k`` sets ``names[i]`` to ``values[i]`` for its records ``i`` in
    ``first[k] : first[k] + count[k]``, in that order.

    The dicts are made whole, one comprehension per number of fields a node sets (a
    dict display costs a fraction of one insertion per call); nodes that set no field
    keep the default (a new empty dict on first use)."""
    for c in np.unique(count).tolist():
        if c == 0:
            continue
        ks = np.flatnonzero(count == c)
        at = first[ks]
        keys = [names[at + j].tolist() for j in range(c)]
        vals = [values[at + j].tolist() for j in range(c)]
        if c == 1:
            dicts = [{k: v} for k, v in zip(keys[0], vals[0])]
        elif c == 2:
            dicts = [{k1: v1, k2: v2} for k1, v1, k2, v2 in zip(keys[0], vals[0], keys[1], vals[1])]
        else:       # a repeated field keeps its first place and its last value, as dict updates do
            dicts = [dict(zip(k, v)) for k, v in zip(zip(*keys), zip(*vals))]
        trusted_values(list(map(nodes.__getitem__, ks.tolist())), dicts)


def build(dec, tb: Tables, root: int, pools: list, counts: list):
    """The nodes of a kernel tape, their DEFs registered in ``dec.ids``; the root node
    (None: NULL), or :data:`SLOW` when a USE names an id nobody defined (the Python
    path then reports it).

    Values are made per kind in bulk (one numpy call and one list per kind) and put in
    the nodes' dicts in tape order, which is the order the Python path sets them in.
    """
    nod, _, w32, w64, b8, by, srec, ch, use, defs, _, rec = pools
    nn, nr, n32, n64, nb8, _, ns, nch, nu, nd = counts
    nod, rec = nod[:nn], rec[:nr]
    # The nodes keep views of these: copy what was used where that is a small part (a
    # subtree deep in a big access unit), so that the rest is freed.
    w32, w64, b8 = (a[:n].copy() if n < len(a) // 2 else a for a, n in ((w32, n32), (w64, n64), (b8, nb8)))
    names: dict[int, str] = {}
    for k in np.flatnonzero(nod[:, 1]).tolist():
        nid, off, ln = nod[k, 1:4].tolist()
        names[k] = (by[off:off + ln].tobytes().decode("utf-8", "replace") if dec.use_names else f"N{nid - 1}")
    # USEs see the DEFs completed before them (the Python path registers a DEF at its end)
    used: list = []
    pending = []
    if nu:
        local: dict = {}
        done = 0
        order = defs[:nd].tolist()
        for nid, before in use[:nu].tolist():
            while done < before:
                local[int(nod[order[done], 1])] = order[done]
                done += 1
            if nid in local:
                pending.append((len(used), local[nid]))
                used.append(None)
            else:
                node = dec.ids.get(nid)
                if node is None:
                    return SLOW
                used.append(node)
    nodes = trusted_nodes(list(map(tb.decls.__getitem__, nod[:, 0].tolist())), names)
    for i, k in pending:
        used[i] = nodes[k]
    # a node reference x: node x (x >= 0), NULL (-1), USE number -2 - x
    table = nodes + [None] + used

    def refs(x: np.ndarray) -> list:
        return list(map(table.__getitem__, np.where(x >= 0, x, nn - 1 - x).tolist()))

    if nr:
        g = rec[:, 1]
        a = rec[:, 2]
        kind = tb.f_kind[g]
        multi = tb.f_multi[g].astype(bool)
        width = tb.f_width[g]
        f32 = w32[:n32].view(np.float32)
        i32 = w32[:n32].view(np.int32)
        strings: list[str] = []
        for off, ln in srec[:ns].tolist():
            if ln < 0:
                dec.saw_od_url = True
                strings.append(f"od:{off}")
            else:
                strings.append(_text(by[off:off + ln].tobytes()))
        where: list[np.ndarray] = []     # record indices, kind by kind
        objs: list = []                  # their values, in that order

        def put(mask, values):
            where.append(np.flatnonzero(mask))
            objs.extend(values)

        sf = ~multi
        for w in (2, 3, 4):
            m = sf & (kind == K_FLOAT) & (width == w)
            if m.any():
                put(m, list(f32[a[m][:, None] + np.arange(w)]))       # (w,) row views
        m = sf & (kind == K_FLOAT) & (width == 1)
        put(m, f32[a[m]].tolist())
        m = sf & (kind == K_INT)
        put(m, i32[a[m]].tolist())
        m = sf & (kind == K_BOOL)
        put(m, (b8[a[m]] != 0).tolist())
        m = sf & (kind == K_TIME)
        put(m, w64[a[m]].view(np.float64).tolist())
        m = sf & ((kind == K_STRING) | (kind == K_URL))
        put(m, [strings[x] for x in a[m].tolist()])
        m = sf & (kind == K_NODE)
        put(m, refs(a[m]))
        m = multi & (kind == K_NODE)
        if m.any():
            kids = refs(ch[:nch])
            put(m, [kids[x:x + n] for x, n in rec[m][:, 2:].tolist()])
        m = multi & (kind != K_NODE)
        if m.any():
            b8v = b8[:nb8].view(np.bool_)
            t64 = w64[:n64].view(np.float64)
            out = []
            for k, x, n, w in zip(kind[m].tolist(), a[m].tolist(), rec[m][:, 3].tolist(), width[m].tolist()):
                if k == K_FLOAT:
                    out.append(f32[x:x + n * w].reshape(n, w) if w > 1 else f32[x:x + n])
                elif k == K_INT:
                    out.append(i32[x:x + n])
                elif k == K_BOOL:
                    out.append(b8v[x:x + n])
                elif k == K_TIME:
                    out.append(t64[x:x + n])
                else:
                    out.append(strings[x:x + n])
            put(m, out)
        perm = np.empty(nr, np.int64)
        perm[np.concatenate(where)] = np.arange(nr)
        _give_values(nodes, nod[:, 4], nod[:, 5], tb.f_names[g], np.fromiter(objs, object, nr)[perm])
    ids = dec.ids
    for k in defs[:nd].tolist():
        ids[int(nod[k, 1])] = nodes[k]
    return table[root if root >= 0 else nn - 1 - root]


__all__ = ["SLOW", "Tables", "fast_node", "tables"]
