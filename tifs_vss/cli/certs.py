"""``tifs certs``: generate a development certificate set (CA, VSS, servo box, ground station) for the Zenoh
mTLS links (:mod:`tifs_vss.stations.certs`)."""

from __future__ import annotations

import argparse
import sys

from ..stations.certs import DEFAULT_DAYS, ROLES, CertError, generate

HELP = "generate a development certificate set (CA, VSS, servo box, ground station) for the Zenoh mTLS links"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("-o", "--out", required=True, help="directory for the certificate set")
    p.add_argument("--days", type=int, default=DEFAULT_DAYS, help="validity [day] (default %(default)s)")
    for role in ROLES:
        flag = role.replace("_", "-")
        p.add_argument(
            f"--{flag}-host",
            action="append",
            default=[],
            metavar="NAME",
            dest=f"{role}_hosts",
            help=f"host name or IP address of the {role.replace('_', ' ')} station (repeatable)",
        )
    p.add_argument("--force", action="store_true", help="replace an existing set")


def run(args: argparse.Namespace) -> int:
    hosts = {role: getattr(args, f"{role}_hosts") for role in ROLES}
    try:
        manifest = generate(args.out, hosts=hosts, days=args.days, force=args.force)
    except CertError as exc:
        print(f"tifs certs: {exc}", file=sys.stderr)
        return 2
    print(f"certificate set in {args.out} ({manifest['made_by']}), valid {args.days} days:")
    print(
        f"  CA              ca.pem  (private key ca/ca.key: keep it on this machine)  sha256 {manifest['ca']['sha256']}"
    )
    for role, info in manifest["stations"].items():
        names = ", ".join(info["subject_alt_names"])
        print(f"  {role:<15} {info['certificate']}, {info['key']}  CN={info['common_name']}  {names}")
    print("copy ca.pem and a station's .pem/.key to that station only (docs/zenoh.md)")
    return 0
