"""Signing keys: file formats, passphrases (SHA-256 as MAVProxy), timestamps, errors."""

from __future__ import annotations

import hashlib

import pytest

from gcs.link.signing import EPOCH_2015_UNIX_S, is_disable_key, load_key, passphrase_to_key, signing_timestamp

from .conftest import KEY


def test_passphrase_is_sha256_of_its_utf8():
    # FIPS 180-2 test vector: SHA-256("abc")
    assert passphrase_to_key("abc").hex() == "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
    assert load_key(passphrase="ünïcode pass") == hashlib.sha256("ünïcode pass".encode()).digest()
    assert load_key(passphrase=b"raw") == hashlib.sha256(b"raw").digest()
    assert len(load_key(passphrase="x")) == 32


@pytest.mark.parametrize("content", [
    KEY,                                  # 32 raw bytes
    KEY.hex().encode(),                   # 64 hex characters
    KEY.hex().encode() + b"\n",           # ... with a newline
    KEY.hex().upper().encode() + b"\r\n",  # ... upper case, CRLF
    b"  " + KEY.hex().encode() + b" \n",  # ... surrounded by blanks
])
def test_key_file_formats(tmp_path, content):
    f = tmp_path / "key"
    f.write_bytes(content)
    assert load_key(file=f) == KEY
    assert load_key(file=str(f)) == KEY


def test_32_hex_digits_are_a_raw_key_not_half_a_hex_key(tmp_path):
    f = tmp_path / "key"
    f.write_bytes(b"0123456789abcdef0123456789abcdef")
    assert load_key(file=f) == b"0123456789abcdef0123456789abcdef"


@pytest.mark.parametrize("content, match", [
    (b"", "got 0 bytes"),
    (KEY[:31], "got 31 bytes"),
    (KEY + b"\n", "got 33 bytes"),
    (KEY.hex().encode()[:-1], "got 63 bytes"),
    (b"zz" * 32, "not hexadecimal"),
    (bytes([0xFF]) * 64, "not hexadecimal"),
])
def test_bad_key_files_are_one_line_errors_without_key_material(tmp_path, content, match):
    f = tmp_path / "key"
    f.write_bytes(content)
    with pytest.raises(ValueError, match=match) as exc:
        load_key(file=f)
    text = str(exc.value)
    assert "\n" not in text
    assert KEY.hex()[:16] not in text.lower() and "zzzz" not in text


def test_missing_file_is_oserror(tmp_path):
    with pytest.raises(OSError):
        load_key(file=tmp_path / "absent")


@pytest.mark.parametrize("kw", [{}, {"file": "k", "passphrase": "p"}])
def test_exactly_one_source(kw):
    with pytest.raises(ValueError, match="exactly one"):
        load_key(**kw)


def test_empty_passphrase_is_refused():
    with pytest.raises(ValueError, match="empty"):
        load_key(passphrase="")


def test_signing_timestamp_is_10us_since_2015():
    assert signing_timestamp(EPOCH_2015_UNIX_S) == 0
    assert signing_timestamp(EPOCH_2015_UNIX_S + 1.0) == 100_000
    assert signing_timestamp(EPOCH_2015_UNIX_S + 86400.25) == 8_640_025_000
    assert signing_timestamp(0.0) == 0  # before 2015: clamped, never negative
    # 2024-01-01T00:00:00Z
    assert signing_timestamp(1704067200.0) == (1704067200 - 1420070400) * 100_000


def test_disable_key_needs_zero_key_and_zero_timestamp():
    assert is_disable_key(bytes(32), 0)
    assert not is_disable_key(bytes(32), 1)
    assert not is_disable_key(KEY, 0)
