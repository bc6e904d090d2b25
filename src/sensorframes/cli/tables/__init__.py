"""Tables in and out: :mod:`.read` (the one reader) and :mod:`.write` (the one atomic writer)."""
