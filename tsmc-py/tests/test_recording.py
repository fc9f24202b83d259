"""The MCAP recording read with the `mcap` Python package, from the file alone: the
channels, schema, metadata and scenario attachment the book (docs/src/recording.md) documents, and every
frame's decoded JSON equal to its raw bytes decoded here independently (COBS,
CRC-32/ISO-HDLC, postcard's varint and little-endian f32) — bit for bit for the
commands' torques."""

from __future__ import annotations

import base64
import json
import struct
import zlib

from mcap.reader import make_reader

from conftest import ROOT

GOLDEN = ROOT / "tsmc-hil" / "tests" / "data" / "section4_pil.mcap"
COMMAND, MEASUREMENT = 4, 3


def cobs_decode(data: bytes) -> bytes:
    out, i = bytearray(), 0
    while i < len(data):
        code = data[i]
        out += data[i + 1 : i + code]
        i += code
        if code < 0xFF and i < len(data):
            out.append(0)
    return bytes(out)


def varint(b: bytes, i: int) -> tuple[int, int]:
    v = shift = 0
    while True:
        v |= (b[i] & 0x7F) << shift
        shift += 7
        i += 1
        if b[i - 1] < 0x80:
            return v, i


def unframe(raw: bytes) -> tuple[int, int, bytes]:
    """(kind, seq, body) of a frame, its CRC checked."""
    assert raw[-1] == 0
    un = cobs_decode(raw[:-1])
    payload, crc = un[:-4], struct.unpack("<I", un[-4:])[0]
    assert zlib.crc32(payload) == crc  # zlib's CRC-32 is CRC-32/ISO-HDLC
    seq, i = varint(payload, 1)
    return payload[0] & 0x0F, seq, payload[i:]


def test_the_golden_recording_reads_with_the_mcap_package():
    with open(GOLDEN, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        topics = {c.id: c.topic for c in summary.channels.values()}
        assert sorted(topics.values()) == ["/tsmc/node_tick", "/tsmc/to_host", "/tsmc/to_node"]
        (schema,) = summary.schemas.values()
        assert (schema.name, schema.encoding) == ("tsmc.Frame", "jsonschema")
        assert json.loads(schema.data)["required"] == ["t", "seq", "kind", "body", "error", "raw"]
        counts = {topics[k]: v for k, v in summary.statistics.channel_message_counts.items()}
        assert counts["/tsmc/to_node"] == 302 and counts["/tsmc/to_host"] == 601
        (meta,) = list(reader.iter_metadata())
        assert meta.name == "tsmc" and meta.metadata["clock"] == "wall"
        assert meta.metadata["joints"] == "2" and meta.metadata["parameters"] == "7"
        (scenario,) = list(reader.iter_attachments())
        assert scenario.name == "scenario.toml" and b'name = "section4"' in scenario.data

        commands = 0
        last_time = 0
        for _, channel, message in reader.iter_messages(log_time_order=False):
            frame = json.loads(message.data)
            assert message.log_time >= last_time  # wall clock, in order
            last_time = message.log_time
            raw = base64.b64decode(frame["raw"])
            kind, seq, body = unframe(raw)
            assert frame["seq"] == seq and frame["error"] is None
            if kind == COMMAND:
                assert channel.topic == "/tsmc/to_host"
                torque = struct.unpack("<2f", body[:8])
                # the JSON's numbers are the f32 values exactly (widened to f64)
                assert [struct.unpack("<f", struct.pack("<f", x))[0] for x in frame["body"]["torque"]] == list(torque)
                assert frame["body"]["status"] == body[8]
                commands += 1
            if kind == MEASUREMENT:
                assert channel.topic == "/tsmc/to_node"
                assert frame["body"]["time_us"] == varint(body, 0)[0]
        assert commands == 300


def test_the_readme_reader_example_prints_what_the_readme_shows(monkeypatch, capsys):
    section = (ROOT / "docs" / "src" / "recording.md").read_text()
    start = section.index("```python") + len("```python")
    block = section[start : section.index("```", start)]
    after = section[section.index("```", start) + 3 :]
    out_start = after.index("```text\n") + len("```text\n")
    shown = after[out_start : after.index("```", out_start)]
    monkeypatch.chdir(ROOT)
    exec(compile(block, "docs/src/recording.md", "exec"), {})
    assert capsys.readouterr().out == shown
