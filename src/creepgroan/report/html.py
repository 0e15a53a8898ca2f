"""The report's HTML: one self-contained file (inline style, images as ``data:`` URIs).

The page declares a Content-Security-Policy that allows no network source at all
(``default-src 'none'``, images only from ``data:``), so a browser viewing it makes no
request beyond the file itself, whatever a picture or a model note contains.
"""

from __future__ import annotations

import base64
import html
import io
from collections.abc import Sequence

__all__ = ["escape", "figure_html", "page", "table_html"]

_STYLE = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 72em; color: #222;
       padding: 0 1em; }
h1 { font-size: 1.6em; } h2 { border-bottom: 1px solid #ccc; margin-top: 2em; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.92em; }
th, td { border: 1px solid #bbb; padding: 0.25em 0.6em; text-align: left; }
th { background: #f0f0f0; } td.num { text-align: right; font-variant-numeric: tabular-nums; }
figure { margin: 1em 0; } figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 0.9em; color: #555; }
pre { background: #f7f7f7; border: 1px solid #ddd; padding: 0.6em; overflow-x: auto;
      font-size: 0.85em; }
nav ul { columns: 2; } .note { color: #555; font-size: 0.92em; }
"""

#: Nothing may be fetched: no scripts, no styles or fonts from elsewhere, images inline only.
CSP = "default-src 'none'; img-src data:; style-src 'unsafe-inline'"


def escape(text) -> str:
    return html.escape(str(text), quote=True)


def figure_html(fig, caption: str, ident: str, *, dpi: int = 110) -> str:
    """A matplotlib figure as an ``<img>`` with a base64 PNG, inside ``<figure>``."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    data = base64.b64encode(buf.getvalue()).decode("ascii")
    return (
        f'<figure id="{escape(ident)}"><img alt="{escape(caption)}" '
        f'src="data:image/png;base64,{data}"><figcaption>{escape(caption)}</figcaption></figure>'
    )


def table_html(header: Sequence[str], rows: Sequence[Sequence], ident: str | None = None) -> str:
    """A table; numbers right-aligned, every cell escaped."""
    head = "".join(f"<th>{escape(h)}</th>" for h in header)
    body = []
    for row in rows:
        cells = []
        for c in row:
            cls = ' class="num"' if isinstance(c, int | float) else ""
            text = f"{c:.4g}" if isinstance(c, float) else c
            cells.append(f"<td{cls}>{escape(text)}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    idattr = f' id="{escape(ident)}"' if ident else ""
    return f"<table{idattr}><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"


def page(title: str, sections: Sequence[tuple[str, str, str]]) -> str:
    """The whole document: a table of contents, then each ``(id, heading, body)``."""
    toc = "".join(f'<li><a href="#{escape(i)}">{escape(h)}</a></li>' for i, h, _ in sections)
    parts = "".join(
        f'<section id="{escape(i)}"><h2>{escape(h)}</h2>{body}</section>' for i, h, body in sections
    )
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        f'<meta http-equiv="Content-Security-Policy" content="{CSP}">'
        f"<title>{escape(title)}</title><style>{_STYLE}</style></head><body>"
        f"<h1>{escape(title)}</h1><nav><ul>{toc}</ul></nav>{parts}</body></html>\n"
    )
