"""Messages on stderr: one line each, bounded in length, whatever the file names and data hold."""

from __future__ import annotations

MESSAGE_CHARS = 2000
"""The longest message line printed; a longer one keeps its start and its end (where the advice is)."""
_CONTROL = {c: f"\\x{c:02x}" for c in range(32) if c != 9} | {10: "\\n", 13: "\\r", 127: "\\x7f"}


def one_line(text: str, limit: int = MESSAGE_CHARS) -> str:
    """``text`` as one line of at most about ``limit`` characters.

    A message's own line breaks (an indented continuation) become spaces; any other control
    character (a newline in a file name) is shown escaped (``\\n``); a longer line keeps its first
    and last characters around the count of those left out.
    """
    lines = [ln.strip() for ln in text.split("\n  ")]
    flat = " ".join(ln for ln in lines if ln).translate(_CONTROL)
    if len(flat) <= limit:
        return flat
    head, tail = flat[: limit * 3 // 4], flat[-(limit // 4):]
    return f"{head} [... {len(flat) - len(head) - len(tail):,} characters left out ...] {tail}"
