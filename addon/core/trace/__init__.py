"""Legacy GL frames captured with apitrace, read back as scene files (docs/legacy-import.md).

bpy-free. apitrace's own tools read the binary trace (`apitrace dump`, with `--blobs` for
client memory); everything after that is GL 2.1's fixed-function state machine replayed in
Python: `dump` (apitrace's text), `frames` (which calls make a frame), `matrices` (§2.11.2),
`lighting` (§2.14 state), `assembly` (§2.6, Table 2.2 provoking vertices), `arrays` (§2.8),
`evaluators` (§5.1), `machine` (the dispatch and state, with the mixins `array_calls`,
`list_calls` §5.4, `eval_calls`, `attribs`), `leftout` (what a scene cannot hold, counted),
`writer` (a version-2 scene), `importer` (the command).
"""


class TraceError(ValueError):
    """A trace that cannot be imported; the message says what and where."""
