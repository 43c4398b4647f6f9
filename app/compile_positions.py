"""Faster kernel compiles: Taichi's source-position text, computed once per source node.

Taichi's Python frontend, while it turns a kernel's Python AST into Taichi IR, formats a
message for every AST node it visits (``ASTTransformerContext.get_pos_info``: the file, the
line and the source line wrapped to 80 columns with a ``^^^`` marker under the node, built
with :class:`textwrap.TextWrapper`), whether or not an error ever uses it. Every ``ti.func``
is inlined and transformed again at each call site, and every model instance compiles its
kernels anew, so the same node's text is formatted again and again: profiled, this was a
third of the frontend's time when the tests build their models.

:func:`memoise_source_positions` keeps each text once it is made, keyed by everything it is
made from (file, line offset, function name, indent, node kind and span, the source lines
themselves), so it is the same text Taichi would have made; compile errors read as before.
It applies to the Taichi versions this project pins (1.7) and leaves others alone.
"""

from __future__ import annotations

from app.taichi_patch import taichi_1_7_patch


@taichi_1_7_patch
def memoise_source_positions() -> None:
    """Make Taichi's ``get_pos_info`` look its texts up; returns whether it was installed.

    Idempotent; a no-op (False) on a Taichi other than 1.7, whose frontend this wraps.
    """
    from taichi.lang.ast.ast_transformer_utils import ASTTransformerContext

    original = ASTTransformerContext.get_pos_info
    texts: dict[tuple, str] = {}

    def get_pos_info(self, node) -> str:
        first, last = node.lineno, node.end_lineno
        body = getattr(node, "body", None)
        body_line = body[0].lineno if isinstance(body, list) and body else None
        key = (self.file, self.lineno_offset, self.func.func.__name__, self.indent,
               type(node), first, last, node.col_offset, node.end_col_offset, body_line,
               tuple(self.src[first - 1:max(first, last)]))
        text = texts.get(key)
        if text is None:
            text = texts[key] = original(self, node)
        return text

    get_pos_info.original = original  # for the tests: the text it would have made
    ASTTransformerContext.get_pos_info = get_pos_info
