"""The README's topic table shows every field of every labelled topic, at its position in data[], with the unit the
schema keeps for it (gfvsi_interfaces.schema.FIELD_UNITS): the one place a reader looks them up."""

from __future__ import annotations

from pathlib import Path

from gfvsi_interfaces import schema

README = Path(__file__).resolve().parents[1] / "README.md"
LABELLED = {schema.MEASUREMENT_TOPIC: schema.Measurement, schema.REFERENCE_TOPIC: schema.Reference,
            schema.COMMAND_TOPIC: schema.Command, schema.STATUS_TOPIC: schema.Status}


def _table_rows() -> dict[str, list[tuple[str, str, str]]]:
    """Topic -> its (data index, field, unit) rows of the README's 'Topics and fields' table."""
    text = README.read_text(encoding="utf-8")
    section = text[text.index("## Topics and fields"):]
    section = section[:section.index("\n## ", 3)]
    rows: dict[str, list[tuple[str, str, str]]] = {}
    topic = ""
    for line in section.splitlines():
        if not line.startswith("| ") or line.startswith(("| topic", "| ---")):
            continue
        cells = [cell.strip() for cell in line.strip("|").split("|")]
        topic = cells[0].strip("`") or topic
        rows.setdefault(topic, []).append((cells[1], cells[2].strip("`"), cells[3]))
    return rows


def test_every_record_field_has_a_unit_in_the_schema() -> None:
    fields = {name for record in LABELLED.values() for name in record._fields}
    assert fields == set(schema.FIELD_UNITS)


def test_the_readme_table_lists_each_labelled_topics_fields_in_order_with_their_units() -> None:
    rows = _table_rows()
    for topic, record in LABELLED.items():
        expected = [(str(i), name, schema.FIELD_UNITS[name] or "-") for i, name in enumerate(record._fields)]
        assert rows[topic] == expected, topic
    assert {schema.TRIP_TOPIC, schema.CLOCK_TOPIC, "/rosout"} <= set(rows)
