"""Rust emitter: walks a CasADi SX Function's instruction list and writes one
straight-line, allocation-free Rust function.

Inputs are `&[f64; N]` (dense, column-major), outputs `&mut [f64; M]`: dense
column-major with structural zeros stored as 0.0 (never computed), or, with
`dense=False`, only the nonzeros in CasADi's column-compressed order (the
caller gets the pattern as `*_ROWS` / `*_COLS` constants). CSE is applied
before emission; an opcode the emitter does not know is an error.
"""

import math
import re

import casadi as ca


class EmitError(Exception):
    """The function cannot be emitted (unknown opcode, sparse input, ...)."""


_BIN = {
    ca.OP_ADD: "{a} + {b}",
    ca.OP_SUB: "{a} - {b}",
    ca.OP_MUL: "{a} * {b}",
    ca.OP_DIV: "{a} / {b}",
    ca.OP_POW: "{a}.powf({b})",
    ca.OP_ATAN2: "{a}.atan2({b})",
    ca.OP_FMIN: "{a}.min({b})",
    ca.OP_FMAX: "{a}.max({b})",
    ca.OP_FMOD: "{a} % {b}",
    ca.OP_COPYSIGN: "{a}.copysign({b})",
    ca.OP_HYPOT: "{a}.hypot({b})",
    ca.OP_LT: "if {a} < {b} {{ 1.0 }} else {{ 0.0 }}",
    ca.OP_LE: "if {a} <= {b} {{ 1.0 }} else {{ 0.0 }}",
    ca.OP_EQ: "if {a} == {b} {{ 1.0 }} else {{ 0.0 }}",
    ca.OP_NE: "if {a} != {b} {{ 1.0 }} else {{ 0.0 }}",
    ca.OP_AND: "if {a} != 0.0 && {b} != 0.0 {{ 1.0 }} else {{ 0.0 }}",
    ca.OP_OR: "if {a} != 0.0 || {b} != 0.0 {{ 1.0 }} else {{ 0.0 }}",
    ca.OP_IF_ELSE_ZERO: "if {a} != 0.0 {{ {b} }} else {{ 0.0 }}",
}

_UN = {
    ca.OP_ASSIGN: "{a}",
    ca.OP_NEG: "-{a}",
    ca.OP_EXP: "{a}.exp()",
    ca.OP_LOG: "{a}.ln()",
    ca.OP_SQRT: "{a}.sqrt()",
    ca.OP_SQ: "{a} * {a}",
    ca.OP_TWICE: "2.0 * {a}",
    ca.OP_INV: "1.0 / {a}",
    ca.OP_SIN: "{a}.sin()",
    ca.OP_COS: "{a}.cos()",
    ca.OP_TAN: "{a}.tan()",
    ca.OP_ASIN: "{a}.asin()",
    ca.OP_ACOS: "{a}.acos()",
    ca.OP_ATAN: "{a}.atan()",
    ca.OP_SINH: "{a}.sinh()",
    ca.OP_COSH: "{a}.cosh()",
    ca.OP_TANH: "{a}.tanh()",
    ca.OP_ASINH: "{a}.asinh()",
    ca.OP_ACOSH: "{a}.acosh()",
    ca.OP_ATANH: "{a}.atanh()",
    ca.OP_FABS: "{a}.abs()",
    ca.OP_FLOOR: "{a}.floor()",
    ca.OP_CEIL: "{a}.ceil()",
    ca.OP_LOG1P: "{a}.ln_1p()",
    ca.OP_EXPM1: "{a}.exp_m1()",
    ca.OP_NOT: "if {a} == 0.0 {{ 1.0 }} else {{ 0.0 }}",
    ca.OP_SIGN: "if {a} > 0.0 {{ 1.0 }} else if {a} < 0.0 {{ -1.0 }} else {{ {a} * 0.0 }}",
}

_OPNAMES = {getattr(ca, n): n for n in dir(ca) if n.startswith("OP_")}


def literal(v):
    """A Rust f64 literal that round-trips `v` exactly."""
    v = float(v)
    if math.isnan(v):
        return "f64::NAN"
    if math.isinf(v):
        return "f64::INFINITY" if v > 0 else "f64::NEG_INFINITY"
    r = repr(v)
    if "e" not in r and "." not in r:
        r += ".0"
    return f"{r}_f64" if not r.startswith("-") else f"({r}_f64)"


def rust_str(s):
    """`s` as a Rust string literal (quotes, backslashes, control characters escaped)."""
    out = []
    for ch in str(s):
        if ch in ('"', "\\"):
            out.append("\\" + ch)
        elif ch == "\n":
            out.append("\\n")
        elif ch == "\t":
            out.append("\\t")
        elif ch == "\r":
            out.append("\\r")
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{{{ord(ch):x}}}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def rust_ident(s):
    s = re.sub(r"[^0-9A-Za-z_]", "_", s)
    return s if not s[:1].isdigit() else "_" + s


def prepare(name, inputs, outputs):
    """An SX Function with zero entries made structural and CSE applied."""
    outs = [ca.sparsify(ca.SX(o)) for o in outputs]
    outs = ca.cse(outs)
    return ca.Function(name, list(inputs), outs)


def emit_function(fn, rust_name, doc, dense=True, in_names=None, out_names=None):
    """Rust source of `pub fn rust_name(...)` computing `fn` (see module doc).

    Returns the source text; `fn.n_instructions()` is the instruction count.
    """
    n_in, n_out = fn.n_in(), fn.n_out()
    in_names = in_names or [rust_ident(fn.name_in(i)) for i in range(n_in)]
    out_names = out_names or [rust_ident(fn.name_out(i)) for i in range(n_out)]
    out_names = [n if n not in in_names else "out_" + n for n in out_names]
    for i in range(n_in):
        sp = fn.sparsity_in(i)
        if not sp.is_dense():
            raise EmitError(f"{rust_name}: input {in_names[i]} must be dense")
    # nonzero index -> position in the output array
    out_pos, out_len, zeros = [], [], []
    for i in range(n_out):
        sp = fn.sparsity_out(i)
        rows, cols = sp.get_triplet()
        if dense:
            pos = [r + c * sp.size1() for r, c in zip(rows, cols)]
            out_len.append(sp.numel())
            zeros.append(sorted(set(range(sp.numel())) - set(pos)))
        else:
            pos = list(range(sp.nnz()))
            out_len.append(sp.nnz())
            zeros.append([])
        out_pos.append(pos)

    sig_in = [f"{in_names[i]}: &[f64; {fn.numel_in(i)}]" for i in range(n_in)]
    sig_out = [f"{out_names[i]}: &mut [f64; {out_len[i]}]" for i in range(n_out)]
    lines = []
    for d in doc.strip().splitlines():
        lines.append(f"/// {d}".rstrip())
    lines.append(f"/// ({fn.n_instructions()} CasADi instructions after CSE.)")
    lines.append("#[inline(never)]")
    lines.append(f"pub fn {rust_name}({', '.join(sig_in + sig_out)}) {{")
    for i in range(n_out):
        for z in zeros[i]:
            lines.append(f"    {out_names[i]}[{z}] = 0.0;")
    # One flat mutable slot per CasADi work element (no nested `let` scopes:
    # rustc's scope tree would be as deep as the instruction list).
    body = []
    used = set()
    const_val = {}
    for k in range(fn.n_instructions()):
        op = fn.instruction_id(k)
        o = fn.instruction_output(k)
        a = fn.instruction_input(k)
        if op == ca.OP_INPUT:
            body.append(f"    let w{o[0]} = {in_names[a[0]]}[{a[1]}];")
            const_val.pop(o[0], None)
        elif op == ca.OP_OUTPUT:
            body.append(f"    {out_names[o[0]]}[{out_pos[o[0]][o[1]]}] = w{a[0]};")
        elif op == ca.OP_CONST:
            c = fn.instruction_constant(k)
            body.append(f"    let w{o[0]} = {literal(c)};")
            const_val[o[0]] = c
        elif op == ca.OP_CONSTPOW:
            e = const_val.get(a[1])
            if e is not None and float(e).is_integer() and abs(e) <= 64:
                expr = f"w{a[0]}.powi({int(e)})"
            else:
                expr = f"w{a[0]}.powf(w{a[1]})"
            body.append(f"    let w{o[0]} = {expr};")
            const_val.pop(o[0], None)
        elif op in _BIN:
            body.append(f"    let w{o[0]} = " + _BIN[op].format(a=f"w{a[0]}", b=f"w{a[1]}") + ";")
            const_val.pop(o[0], None)
        elif op in _UN:
            body.append(f"    let w{o[0]} = " + _UN[op].format(a=f"w{a[0]}") + ";")
            const_val.pop(o[0], None)
        else:
            raise EmitError(f"{rust_name}: unsupported CasADi opcode {_OPNAMES.get(op, op)} (instruction {k})")
    lines.extend(body)
    lines.append("}")
    src = "\n".join(lines) + "\n"
    if not dense:
        for i in range(n_out):
            sp = fn.sparsity_out(i)
            rows, cols = sp.get_triplet()
            up = rust_ident(f"{rust_name}_{out_names[i]}").upper()
            src += f"/// Row of each nonzero of `{out_names[i]}` in `{rust_name}` (column-compressed order).\n"
            src += f"pub const {up}_ROWS: [usize; {len(rows)}] = [{', '.join(map(str, rows))}];\n"
            src += f"/// Column of each nonzero of `{out_names[i]}` in `{rust_name}`.\n"
            src += f"pub const {up}_COLS: [usize; {len(cols)}] = [{', '.join(map(str, cols))}];\n"
    return src
