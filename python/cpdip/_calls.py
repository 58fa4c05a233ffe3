"""What the compiled functions lack as Python functions: a signature that
inspect.signature, help() and editors read (pybind11 writes it only as the
docstring's first line), and messages that name the keyword misspelt or the
argument of the wrong type where pybind11 says "incompatible function
arguments" and lists every overload.

wrap(fn) returns a function that calls fn and nothing else on the way in: a
call that works costs one Python frame. Only a call pybind11 refuses is
looked at again, against the signature, to say what was wrong."""

import ast
import difflib
import functools
import inspect

# what pybind11 takes for the annotations its signature lines carry
_EXPECTED = {
    "int": ("a whole number", lambda v: isinstance(v, int) or hasattr(v, "__index__")),
    "float": ("a number", lambda v: hasattr(v, "__float__") and not isinstance(v, (str, bytes))),
    "bool": ("True or False", lambda v: isinstance(v, bool) or type(v).__name__ == "bool_"),
    "str": ("a string", lambda v: isinstance(v, str)),
}


def _literal(node):
    try:
        return ast.literal_eval(node)
    except ValueError:
        return ast.unparse(node)


def signature_of(fn):
    """The inspect.Signature of a pybind11 function from its docstring's
    first line, "name(a: T = v, *, b: T) -> R"; None when it has several
    overloads or the line does not parse."""
    lines = (fn.__doc__ or "").splitlines()
    name = getattr(fn, "__name__", "")
    if not lines or not lines[0].startswith(name + "("):
        return None
    try:
        tree = ast.parse("def f" + lines[0][len(name):] + ": pass")
    except SyntaxError:
        return None
    a = tree.body[0].args
    kinds = inspect.Parameter
    annotation = lambda arg: ast.unparse(arg.annotation) if arg.annotation else kinds.empty
    params = []
    positional = a.posonlyargs + a.args
    defaults = [None] * (len(positional) - len(a.defaults)) + list(a.defaults)
    for arg, d in zip(positional, defaults):
        params.append(kinds(arg.arg, kinds.POSITIONAL_OR_KEYWORD, annotation=annotation(arg),
                            default=kinds.empty if d is None else _literal(d)))
    for arg, d in zip(a.kwonlyargs, a.kw_defaults):
        params.append(kinds(arg.arg, kinds.KEYWORD_ONLY, annotation=annotation(arg),
                            default=kinds.empty if d is None else _literal(d)))
    returns = tree.body[0].returns
    try:
        return inspect.Signature(params, return_annotation=ast.unparse(returns) if returns
                                 else inspect.Signature.empty)
    except ValueError:
        return None


def _explain(name, sig, args, kwargs, message):
    # what a refused call got wrong, in the terms of its signature
    known = [p for p in sig.parameters if p != "self"]
    for key in kwargs:
        if key not in sig.parameters:
            close = difflib.get_close_matches(key, known, n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            return (f"{name}(): unknown keyword argument '{key}'{hint}; it takes: "
                    f"{', '.join(known)}")
    try:
        bound = sig.bind(*args, **kwargs)
    except TypeError as e:
        return f"{name}(): {e}; it takes: {', '.join(known)}"
    for key, value in bound.arguments.items():
        expected = _EXPECTED.get(sig.parameters[key].annotation)
        if expected and not expected[1](value):
            return f"{name}(): {key} = {value!r}: expected {expected[0]}"
    return message


def wrap(fn, name=None):
    """fn with its signature, and its refused calls explained (a TypeError
    naming the argument); the same fn when its signature cannot be read."""
    sig = signature_of(fn)
    if sig is None:
        return fn
    name = name or fn.__name__

    @functools.wraps(fn)
    def call(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except TypeError as e:
            text = str(e)
            if "incompatible function arguments" not in text and \
                    "incompatible constructor arguments" not in text:
                raise
            raise TypeError(_explain(name, sig, args, kwargs, text)) from None

    call.__signature__ = sig
    return call


def wrap_class(cls):
    """Each public method of a pybind11 class (and its constructor) wrapped
    in place; properties and special methods other than __init__ are left."""
    for key, member in list(vars(cls).items()):
        if key.startswith("_") and key != "__init__":
            continue
        if isinstance(member, staticmethod):
            wrapped = wrap(member.__func__, f"{cls.__name__}.{key}")
            if wrapped is not member.__func__:
                setattr(cls, key, staticmethod(wrapped))
        elif type(member).__name__ == "instancemethod" or inspect.isbuiltin(member):
            fn = member.__func__ if hasattr(member, "__func__") else member
            label = cls.__name__ if key == "__init__" else f"{cls.__name__}.{key}"
            wrapped = wrap(fn, label)
            if wrapped is not fn:
                setattr(cls, key, wrapped)
    return cls
