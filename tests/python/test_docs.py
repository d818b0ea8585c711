"""Every function, class, method and property of the module has a docstring, and
help(synthrl) lists them."""
import inspect
import pydoc
import re

import synthrl


def described(doc, name):
    """True when the docstring has text besides pybind11's signature lines."""
    text = [l for l in (doc or "").splitlines()
            if l.strip() and l.strip() != "Overloaded function."
            and not re.match(rf"^\s*(\d+\. )?{re.escape(name)}\(.*\) -> ", l)]
    return bool(text)


def public_members():
    for name in dir(synthrl):
        if name.startswith("_"):
            continue
        obj = getattr(synthrl, name)
        yield name, obj
        if inspect.isclass(obj) and not hasattr(obj, "__members__"):  # enums: pybind11's own
            for m, v in vars(obj).items():
                if not m.startswith("_") or m in ("__init__", "__next__", "__iter__", "__len__"):
                    yield f"{name}.{m}", v


def test_every_function_class_and_property_is_documented():
    undocumented = []
    count = 0
    for qual, obj in public_members():
        short = qual.rsplit(".", 1)[-1]
        if isinstance(obj, (str, bool, int)):
            continue
        count += 1
        doc = obj.__doc__ if not isinstance(obj, property) else obj.fget.__doc__ or obj.__doc__
        if inspect.isclass(obj) or isinstance(obj, property):
            ok = bool((doc or "").strip())
        else:
            ok = described(doc, short)
        if not ok:
            undocumented.append(qual)
    assert count > 150
    assert undocumented == []


def test_help_lists_the_functions_and_classes():
    text = pydoc.render_doc(synthrl, renderer=pydoc.plaintext)
    for name in ["MarkovChain", "IidTokens", "IdentityTask", "MappingTask", "SyntheticMdp",
                 "IidTransitions", "IdentityTransitions", "MappingTransitions", "Dataset",
                 "read_d4rl", "write_minari", "normalized_score", "Env", "rollout", "CqlTrainer",
                 "CqlPretrainer", "DtTrainer", "GptPretrainer", "next_token_floor",
                 "forward_dynamics_floor"]:
        assert name in text, name
    assert "The next n sequences" in text  # method docstrings, not only names
