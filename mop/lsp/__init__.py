"""The MOP language server: `server.py` speaks the protocol (pygls), and
`analysis.py` answers the questions — diagnostics, hovers, completions,
definitions — from the compiler's own parse, check and schedule, so that it
can be tested without a client."""
