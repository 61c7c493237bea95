"""Numbers as a person reads them, for every product (reports, pages, command output): significant
digits, and a word or a dash where a value is missing; and the products' templates."""
from __future__ import annotations

import math

import jinja2
import numpy as np


def fmt(v, spec: str = ".4g", missing: str = "–") -> str:
    """``v`` formatted with ``spec``; ``missing`` for None or NaN, ∞ for an infinite float; a
    value that is not a number as its ``str``."""
    if v is None:
        return missing
    if isinstance(v, (float, np.floating)):
        if math.isinf(v):
            return "∞" if v > 0 else "−∞"
        return missing if not math.isfinite(v) else format(float(v), spec)
    return str(v)


def numbers(values, spec: str = ".6g") -> str:
    """A number or a list of them as a person reads them: significant digits, comma-separated, and
    "none" for None or an empty list."""
    if values is None:
        return "none"
    if not isinstance(values, (list, tuple)):
        values = [values]
    return ", ".join(format(float(v), spec) for v in values) or "none"


#: the templates of ``validate/templates``: an undefined name an error; the HTML pages (``*.html.j2``) escaped,
#: the rest (the figure captions, the notebook's cells) plain text; numbers by the ``fmt`` filter (:func:`fmt`)
TEMPLATES = jinja2.Environment(loader=jinja2.PackageLoader("validate", "templates"),
                               autoescape=jinja2.select_autoescape(["html.j2"]), undefined=jinja2.StrictUndefined)
TEMPLATES.filters.update(fmt=fmt, spec=format, repr=repr)
TEMPLATES.tests["startswith"] = str.startswith
