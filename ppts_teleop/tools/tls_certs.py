"""
Certificates for the TLS link of a two-host run, made at set-up with ``cryptography``.

One private certificate authority (CA) signs one certificate per side (``operator``,
``robot``). Every participant presents its side's certificate and accepts only peers whose
certificate the CA signed (mutual TLS: Fast DDS ``VERIFY_PEER`` and
``VERIFY_FAIL_IF_NO_PEER_CERT``). Keys are ECDSA P-256, written unencrypted with mode 0600:
keep the folder private, never commit it.
"""
import datetime
import ipaddress
import os
from pathlib import Path

__all__ = ['make_certificates', 'Certificates', 'SIDES']

SIDES = ('operator', 'robot')


class Certificates:
    """Paths of the CA certificate and of each side's certificate chain and key (PEM)."""

    def __init__(self, folder):
        """Certificates in ``folder`` (as :func:`make_certificates` writes them)."""
        self.folder = Path(folder)
        self.ca = self.folder / 'ca.pem'

    def cert(self, side):
        """Certificate chain file of ``side`` (its certificate, then the CA's)."""
        return self.folder / f'{side}.pem'

    def key(self, side):
        """Private key file of ``side``."""
        return self.folder / f'{side}_key.pem'


def _name(common_name):
    from cryptography.x509.oid import NameOID
    from cryptography import x509
    return x509.Name([x509.NameAttribute(NameOID.ORGANIZATION_NAME, 'ppts_teleop test link'),
                      x509.NameAttribute(NameOID.COMMON_NAME, common_name)])


def _write_private(path, data):
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    with os.fdopen(fd, 'wb') as handle:
        handle.write(data)


def make_certificates(folder, addresses=None, days=7):
    """
    Write a CA and one certificate per side into ``folder``; return :class:`Certificates`.

    ``addresses``: optional {side: IPv4 address} put in the certificate's subject alternative
    names. Validity: ``days`` from now (short: these are made for one run or one deployment).
    """
    from cryptography import x509
    from cryptography.hazmat.primitives import hashes, serialization
    from cryptography.hazmat.primitives.asymmetric import rsa
    from cryptography.x509.oid import ExtendedKeyUsageOID

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    now = datetime.datetime.now(datetime.timezone.utc)
    start, end = now - datetime.timedelta(minutes=5), now + datetime.timedelta(days=days)
    pem = serialization.Encoding.PEM
    ca_key = rsa.generate_private_key(public_exponent=65537, key_size=2048)
    ca_name = _name('ppts_teleop link CA')
    ca_cert = (x509.CertificateBuilder().subject_name(ca_name).issuer_name(ca_name)
               .public_key(ca_key.public_key()).serial_number(x509.random_serial_number())
               .not_valid_before(start).not_valid_after(end)
               .add_extension(x509.BasicConstraints(ca=True, path_length=0), critical=True)
               .add_extension(x509.KeyUsage(False, False, False, False, False, True, True,
                                            False, False), critical=True)
               .sign(ca_key, hashes.SHA256()))
    certs = Certificates(folder)
    certs.ca.write_bytes(ca_cert.public_bytes(pem))
    for side in SIDES:
        key = rsa.generate_private_key(public_exponent=65537, key_size=2048)
        sans = [x509.DNSName(f'{side}.ppts-teleop.invalid')]
        if addresses and side in addresses:
            sans.append(x509.IPAddress(ipaddress.IPv4Address(addresses[side])))
        cert = (x509.CertificateBuilder().subject_name(_name(side)).issuer_name(ca_name)
                .public_key(key.public_key()).serial_number(x509.random_serial_number())
                .not_valid_before(start).not_valid_after(end)
                .add_extension(x509.BasicConstraints(ca=False, path_length=None), critical=True)
                .add_extension(x509.ExtendedKeyUsage([ExtendedKeyUsageOID.SERVER_AUTH,
                                                      ExtendedKeyUsageOID.CLIENT_AUTH]),
                               critical=False)
                .add_extension(x509.SubjectAlternativeName(sans), critical=False)
                .sign(ca_key, hashes.SHA256()))
        certs.cert(side).write_bytes(cert.public_bytes(pem) + ca_cert.public_bytes(pem))
        _write_private(certs.key(side), key.private_bytes(
            pem, serialization.PrivateFormat.TraditionalOpenSSL,
            serialization.NoEncryption()))
    return certs
