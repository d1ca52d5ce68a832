"""Rust emitter for very long kernels: the instruction list of one CasADi SX
Function cut into straight-line parts of at most `max_stmts` instructions.

rustc (LLVM) compiles one straight-line function in time superlinear in its
length: a 263k-instruction Hessian had not compiled after 25 minutes,
while the same work cut into parts of a few thousand statements compiles in
time linear in the total. Each part is its own `#[inline(never)]` function;
a value defined in one part and used in a later one passes through a scratch
array indexed by CasADi's work slot (CasADi never reuses a slot while its
value is live, so a slot holds the value from its store at the end of the
defining part until its last use). Values used only inside their part stay
locals. Output: only the structural nonzeros, in column-compressed order
(as `emit_rust.emit_function(dense=False)`).
"""

import casadi as ca

from .emit_rust import _BIN, _OPNAMES, _UN, EmitError, literal, rust_ident


def _expr(fn, k, op, args, exponent):
    """Right-hand side of value instruction k with argument names `args`
    (`exponent`: the constant second argument of a CONSTPOW, if known)."""
    if op == ca.OP_CONST:
        return literal(fn.instruction_constant(k))
    if op == ca.OP_CONSTPOW:
        if exponent is not None and float(exponent).is_integer() and abs(exponent) <= 64:
            return f"{args[0]}.powi({int(exponent)})"
        return f"{args[0]}.powf({args[1]})"
    if op in _BIN:
        return _BIN[op].format(a=args[0], b=args[1])
    if op in _UN:
        return _UN[op].format(a=args[0])
    raise EmitError(f"unsupported CasADi opcode {_OPNAMES.get(op, op)} (instruction {k})")


def _definitions(fn):
    """Per instruction: the defining instruction of each argument slot."""
    cur, uses = {}, []
    for k in range(fn.n_instructions()):
        op = fn.instruction_id(k)
        a = fn.instruction_input(k)
        if op == ca.OP_INPUT:
            uses.append([])
        elif op == ca.OP_OUTPUT:
            uses.append([cur[a[0]]])
        elif op in (ca.OP_CONST,):
            uses.append([])
        elif op in _UN:
            uses.append([cur[a[0]]])
        else:
            uses.append([cur[a[0]], cur[a[1]]])
        if op != ca.OP_OUTPUT:
            cur[fn.instruction_output(k)[0]] = k
    return uses


def emit_chunked(fn, rust_name, doc, max_stmts, in_names, out_name):
    """Rust source of `pub fn rust_name(inputs.., out, scratch)` and its parts.

    One output (sparse, column-compressed nonzeros); `scratch` must hold
    `fn.sz_w()` values (the `{NAME}_SCRATCH` constant). Returns the source.
    """
    if fn.n_out() != 1:
        raise EmitError(f"{rust_name}: one output expected")
    for i in range(fn.n_in()):
        if not fn.sparsity_in(i).is_dense():
            raise EmitError(f"{rust_name}: input {in_names[i]} must be dense")
    n = fn.n_instructions()
    uses = _definitions(fn)
    part_of = [k // max_stmts for k in range(n)]
    n_parts = part_of[-1] + 1 if n else 0
    # A definition is stored when a later part uses it.
    stored = set()
    for k, us in enumerate(uses):
        for d in us:
            if part_of[d] < part_of[k]:
                stored.add(d)
    slot = {k: fn.instruction_output(k)[0] for k in range(n) if fn.instruction_id(k) != ca.OP_OUTPUT}
    const_val = {k: fn.instruction_constant(k) for k in range(n) if fn.instruction_id(k) == ca.OP_CONST}
    nnz = fn.sparsity_out(0).nnz()
    sig_in = [f"{in_names[i]}: &[f64; {fn.numel_in(i)}]" for i in range(fn.n_in())]
    sig = ", ".join(sig_in + [f"{out_name}: &mut [f64; {nnz}]", f"s: &mut [f64; {max(fn.sz_w(), 1)}]"])
    upper = rust_ident(rust_name).upper()
    src = []
    for p in range(n_parts):
        ks = range(p * max_stmts, min(n, (p + 1) * max_stmts))
        src.append(_part(fn, rust_name, p, ks, uses, part_of, stored, slot, const_val, in_names, out_name, sig))
    head = [f"/// {d}".rstrip() for d in doc.strip().splitlines()]
    head.append(f"/// ({n} CasADi instructions after CSE, in {n_parts} parts of at most {max_stmts}.)")
    head.append(f"pub fn {rust_name}({sig}) {{")
    args = ", ".join(in_names + [out_name, "s"])
    head.extend(f"    {rust_name}_part{p}({args});" for p in range(n_parts))
    head.append("}")
    rows, cols = fn.sparsity_out(0).get_triplet()
    tail = [
        f"/// Scratch values `{rust_name}` needs.",
        f"pub const {upper}_SCRATCH: usize = {max(fn.sz_w(), 1)};",
        f"/// Row of each nonzero of `{rust_name}` (column-compressed order).",
        f"pub const {upper}_ROWS: [usize; {len(rows)}] = [{', '.join(map(str, rows))}];",
        f"/// Column of each nonzero of `{rust_name}`.",
        f"pub const {upper}_COLS: [usize; {len(cols)}] = [{', '.join(map(str, cols))}];",
    ]
    return "\n".join(head) + "\n\n" + "\n".join(src) + "\n".join(tail) + "\n"


def _part(fn, rust_name, p, ks, uses, part_of, stored, slot, const_val, in_names, out_name, sig):
    """One part: loads of earlier parts' values, the statements, the stores."""
    lines = ["#[inline(never)]", "#[allow(unused_variables)]", f"fn {rust_name}_part{p}({sig}) {{"]
    loaded = set()
    body = []
    for k in ks:
        op = fn.instruction_id(k)
        a = fn.instruction_input(k)
        for d in uses[k]:
            if part_of[d] < p and d not in loaded:
                loaded.add(d)
                lines.append(f"    let v{d} = s[{slot[d]}];")
        if op == ca.OP_INPUT:
            body.append(f"    let v{k} = {in_names[a[0]]}[{a[1]}];")
        elif op == ca.OP_OUTPUT:
            body.append(f"    {out_name}[{fn.instruction_output(k)[1]}] = v{uses[k][0]};")
        else:
            exponent = const_val.get(uses[k][1]) if op == ca.OP_CONSTPOW else None
            body.append(f"    let v{k} = {_expr(fn, k, op, [f'v{d}' for d in uses[k]], exponent)};")
        if k in stored:
            body.append(f"    s[{slot[k]}] = v{k};")
    lines.extend(body)
    lines.append("}")
    return "\n".join(lines) + "\n"
