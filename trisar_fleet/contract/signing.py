"""MAVLink 2 signing, what both ends agree on: the key file, the clock, the unsigned exceptions.

A key file holds the 32-byte secret as 64 hex digits (whitespace around them is ignored), the
form `--signing-key FILE` takes on every command (docs/trust.md). Timestamps count 10 us units
since 1 January 2015, as mavlink.io's message signing defines them. ArduPilot accepts two
messages unsigned on a signed link, RADIO_STATUS and RADIO (a telemetry radio injects them and
cannot sign), and so do we; its third exception, everything on USB, has no counterpart here.
Imports no pymavlink: the ids are MAVLink's, fixed by the common dialect.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass
from pathlib import Path

from trisar_fleet.contract.errors import TrisarError

SECRET_BYTES = 32
SETUP_SIGNING_ID = 256
RADIO_STATUS_ID = 109
RADIO_ID = 166
UNSIGNED_ACCEPTED_IDS = frozenset({RADIO_STATUS_ID, RADIO_ID})
EPOCH_2015_S = 1420070400
TICKS_PER_S = 100_000  # 10 us units


class SigningKeyError(TrisarError):
    """A signing key file is missing, unreadable or not 64 hex digits."""


@dataclass(frozen=True, slots=True)
class SigningKeyFile:
    """A key file as read at the command-line edge; str() gives the path back for child argv."""

    path: Path
    secret: bytes

    def __str__(self) -> str:
        return str(self.path)


def read_signing_key(path: str | Path) -> SigningKeyFile:
    """Return the key a file holds; raise SigningKeyError saying what is wrong with it."""
    path = Path(path)
    try:
        text = path.read_text(encoding="ascii").strip()
    except (OSError, UnicodeDecodeError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise SigningKeyError(f"signing key file {path}: {reason}") from exc
    if len(text) != 2 * SECRET_BYTES:
        raise SigningKeyError(
            f"signing key file {path}: {len(text)} characters, not {2 * SECRET_BYTES} hex digits"
        )
    try:
        secret = bytes.fromhex(text)
    except ValueError as exc:
        raise SigningKeyError(f"signing key file {path}: not hex digits") from exc
    return SigningKeyFile(path, secret)


def signing_key_arg(text: str) -> SigningKeyFile:
    """argparse type of --signing-key: a bad file is one usage line and exit 2."""
    try:
        return read_signing_key(text)
    except SigningKeyError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from exc


SIGNING_KEY_HELP = (
    "MAVLink 2 signing: FILE holds the 32-byte secret as 64 hex digits; sign every frame sent "
    "and accept only correctly signed, fresh ones (default: no signing)"
)


def add_signing_argument(parser: argparse.ArgumentParser | argparse._ArgumentGroup) -> None:
    """Register --signing-key on a ground-side command (the drone's is in its option table)."""
    parser.add_argument(
        "--signing-key", type=signing_key_arg, default=None, metavar="FILE", help=SIGNING_KEY_HELP
    )


def signing_timestamp(wall_s: float | None = None) -> int:
    """Return the signing timestamp of a wall-clock time (now by default)."""
    now = time.time() if wall_s is None else wall_s
    return int(max(0.0, now - EPOCH_2015_S) * TICKS_PER_S)


def disables_signing(secret: bytes, initial_timestamp: int) -> bool:
    """Return True for SETUP_SIGNING's "off" form: an all-zero key and timestamp 0."""
    return initial_timestamp == 0 and not any(secret)
