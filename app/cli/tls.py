"""The certificate of ``legpress serve --https``: the user's own, or a self-signed one kept in
the data dir.

A phone's browser gives a page its motion sensors only in a secure context: over HTTPS, or from
``localhost`` (W3C Secure Contexts). A coach's laptop on the gym's network is neither, so
``serve --https`` makes a self-signed certificate for the names and addresses the phone may use
(``localhost``, the loopback addresses, the machine's name and its address on the network),
keeps it in ``DATA_DIR/tls/`` and makes a new one only when it expires within
:data:`RENEW_BEFORE` or no longer names the machine's address. The phone shows a warning once
(or trusts the certificate); a real certificate goes in front, in a reverse proxy (README).
"""

from __future__ import annotations

import datetime as dt
import ipaddress
import os
import pathlib
import socket
import ssl
from dataclasses import dataclass

from app.core.errors import AppError

#: How long a self-signed certificate is valid: Apple's limit for a TLS server certificate.
VALIDITY = dt.timedelta(days=397)
#: A kept certificate expiring sooner than this is made anew.
RENEW_BEFORE = dt.timedelta(days=30)
_Address = ipaddress.IPv4Address | ipaddress.IPv6Address


class CertificateError(AppError):
    """A certificate or key that cannot be served (the message says which and why)."""


@dataclass(frozen=True)
class Certificate:
    """The files ``uvicorn`` serves, and what the start-up message tells the user.

    Attributes
    ----------
    certfile, keyfile : pathlib.Path
        The PEM certificate (chain) and its private key.
    sha256 : str
        The certificate's SHA-256 fingerprint (colon-separated hex), to compare with what the
        phone shows.
    self_signed : bool
        Made here (in the data dir), not the user's.
    """

    certfile: pathlib.Path
    keyfile: pathlib.Path
    sha256: str
    self_signed: bool


def user_certificate(certfile: pathlib.Path, keyfile: pathlib.Path) -> Certificate:
    """The user's certificate and key, checked to load and to match before the server starts.

    Raises
    ------
    CertificateError
        Where either file cannot be read, or the key is not the certificate's.
    """
    try:
        ssl.create_default_context(ssl.Purpose.CLIENT_AUTH).load_cert_chain(certfile, keyfile)
    except (OSError, ssl.SSLError) as exc:
        raise CertificateError(
            f"cannot serve the certificate {certfile} with the key {keyfile} ({exc}): give a "
            "PEM certificate and its own unencrypted PEM key"
        ) from None
    return Certificate(certfile, keyfile, _fingerprint(certfile), self_signed=False)


def self_signed_certificate(data_dir: pathlib.Path, host: str) -> Certificate:
    """The data dir's self-signed certificate for ``host`` and this machine, made where missing,
    expiring within :data:`RENEW_BEFORE` or not naming an address it is to be reached at."""
    folder = data_dir / "tls"
    certfile, keyfile = folder / "cert.pem", folder / "key.pem"
    names, addresses = _names_and_addresses(host)
    if not (certfile.exists() and keyfile.exists() and _still_good(certfile, names, addresses)):
        folder.mkdir(parents=True, exist_ok=True)
        _write_self_signed(certfile, keyfile, names, addresses)
    return Certificate(certfile, keyfile, _fingerprint(certfile), self_signed=True)


def network_address() -> str | None:
    """This machine's address on the network it routes through (what a phone beside it reaches),
    or None without one. A UDP socket's connect sends nothing: it only picks the route."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        try:
            probe.connect(("192.0.2.1", 9))  # TEST-NET-1 (RFC 5737): never a real host
            address: str = probe.getsockname()[0]
        except OSError:
            return None
    return None if ipaddress.ip_address(address).is_loopback else address


def _names_and_addresses(host: str) -> tuple[list[str], list[_Address]]:
    names = ["localhost"]
    hostname = socket.gethostname()
    if hostname and hostname != "localhost":
        names.append(hostname)
    addresses: list[_Address] = [ipaddress.ip_address("127.0.0.1"), ipaddress.ip_address("::1")]
    for candidate in (host, network_address()):
        if candidate is None:
            continue
        try:
            address = ipaddress.ip_address(candidate)
        except ValueError:
            if candidate not in names:
                names.append(candidate)  # a host name given to --host
            continue
        if not address.is_unspecified and address not in addresses:
            addresses.append(address)
    return names, addresses


def _still_good(certfile: pathlib.Path, names: list[str], addresses: list[_Address]) -> bool:
    from cryptography import x509

    try:
        cert = x509.load_pem_x509_certificate(certfile.read_bytes())
        san = cert.extensions.get_extension_for_class(x509.SubjectAlternativeName).value
    except (ValueError, x509.ExtensionNotFound):
        return False
    left = cert.not_valid_after_utc - dt.datetime.now(dt.UTC)
    covered = set(san.get_values_for_type(x509.DNSName)) >= set(names) and set(
        san.get_values_for_type(x509.IPAddress)
    ) >= set(addresses)
    return left > RENEW_BEFORE and covered


def _write_self_signed(
    certfile: pathlib.Path, keyfile: pathlib.Path, names: list[str], addresses: list[_Address]
) -> None:
    """An ECDSA P-256 key and a certificate a browser accepts for a server once trusted: the
    names and addresses as subject alternative names, server authentication, not a CA."""
    from cryptography import x509
    from cryptography.hazmat.primitives import hashes, serialization
    from cryptography.hazmat.primitives.asymmetric import ec
    from cryptography.x509.oid import ExtendedKeyUsageOID, NameOID

    key = ec.generate_private_key(ec.SECP256R1())
    subject = x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, f"legpress on {names[-1]}")])
    now = dt.datetime.now(dt.UTC)
    alternative: list[x509.GeneralName] = [x509.DNSName(n) for n in names]
    alternative += [x509.IPAddress(a) for a in addresses]
    cert = (
        x509.CertificateBuilder()
        .subject_name(subject)
        .issuer_name(subject)
        .public_key(key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(now - dt.timedelta(minutes=5))  # a phone's clock a little behind
        .not_valid_after(now + VALIDITY)
        .add_extension(x509.SubjectAlternativeName(alternative), critical=False)
        .add_extension(x509.BasicConstraints(ca=False, path_length=None), critical=True)
        .add_extension(x509.ExtendedKeyUsage([ExtendedKeyUsageOID.SERVER_AUTH]), critical=False)
        .sign(key, hashes.SHA256())
    )
    pem_key = key.private_bytes(
        serialization.Encoding.PEM,
        serialization.PrivateFormat.PKCS8,
        serialization.NoEncryption(),
    )
    # the key readable by its owner only, written before the certificate that names it
    descriptor = os.open(keyfile, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    with os.fdopen(descriptor, "wb") as out:
        out.write(pem_key)
    os.chmod(keyfile, 0o600)
    certfile.write_bytes(cert.public_bytes(serialization.Encoding.PEM))


def _fingerprint(certfile: pathlib.Path) -> str:
    """The SHA-256 fingerprint of the file's first certificate (the server's own)."""
    from cryptography import x509
    from cryptography.hazmat.primitives import hashes

    cert = x509.load_pem_x509_certificate(certfile.read_bytes())
    return ":".join(f"{b:02X}" for b in cert.fingerprint(hashes.SHA256()))
