"""docs/protocol.md's byte tables are generated from the message table, never written by hand."""
from pathlib import Path

from protocol import doc


def test_protocol_doc_tables_match_the_message_table():
    text = (Path(__file__).resolve().parents[1] / "docs" / "protocol.md").read_text()
    start = text.index("<!-- tables -->\n") + len("<!-- tables -->\n")
    end = text.index("<!-- /tables -->")
    assert text[start:end] == doc.render(), "regenerate with: python -m protocol.doc"
