"""Which lavapipe the Vulkan loader opens: the system's, a project driver, or an ICD json by path.

Takes `--driver NAME|PATH` (the commands that render), `RENDERER_DRIVER` (tests, scripts) or the
loader's own `VK_DRIVER_FILES` / `VK_ICD_FILENAMES`, in that order of precedence; hands on the ICD
json path that the loader must read, set in both loader variables before the first Vulkan instance,
and `describe()`, the name and path recorded in `renderer info`, compare reports, bench reports and
golden metadata. Project drivers are folders under `.drivers/` (made by scripts/drivers.sh), each
with one `lvp_icd*.json`; "system" is the driver of the Debian package mesa-vulkan-drivers, whose ICD json
is named `lvp_icd.x86_64.json` on Debian 12 and `lvp_icd.json` on Debian 13: every lavapipe ICD is found by
`lvp_icd*.json` here, and only here (scripts/test.sh asks `python -m renderer.drivers --suite-icds`).
No Vulkan import here: selection must happen before the loader starts.
"""

from __future__ import annotations

import os
from pathlib import Path

from .errors import InputError

SYSTEM = "system"
SYSTEM_ICD_DIR = Path("/usr/share/vulkan/icd.d")
# The project checkout's driver folder (an editable install runs from the checkout); RENDERER_DRIVERS_DIR
# points elsewhere, for an installed package or a shared folder.
PROJECT_DRIVERS = Path(__file__).resolve().parent.parent / ".drivers"
LOADER_VARIABLES = ("VK_DRIVER_FILES", "VK_ICD_FILENAMES")  # the first wins in loaders >= 1.3.207


def drivers_dir() -> Path:
    return Path(os.environ.get("RENDERER_DRIVERS_DIR") or PROJECT_DRIVERS)


def lavapipe_icd(folder: Path) -> Path | None:
    """The lavapipe ICD json in `folder`, by any `lvp_icd*.json` name: this machine's architecture's
    (`lvp_icd.x86_64.json`) first, then one that names none (`lvp_icd.json`), then any other."""
    try:
        found = sorted(p for p in folder.glob("lvp_icd*.json") if p.is_file())
    except OSError:
        return None
    machine = os.uname().machine if hasattr(os, "uname") else ""

    def rank(path: Path) -> int:
        middle = path.name[len("lvp_icd"):-len(".json")]
        return 0 if machine and middle == f".{machine}" else 1 if middle == "" else 2

    return min(found, key=rank) if found else None


def system_icd() -> Path | None:
    return lavapipe_icd(SYSTEM_ICD_DIR)


def _icd_in(folder: Path) -> Path | None:
    if not (folder / ".complete").exists():  # scripts/drivers.sh writes it last: a partial unpack is no driver
        return None
    return lavapipe_icd(folder)


def installed() -> dict[str, Path]:
    """The project drivers that are completely installed: name -> ICD json."""
    found = {}
    base = drivers_dir()
    if base.is_dir():
        for folder in sorted(base.iterdir()):
            icd = _icd_in(folder) if folder.is_dir() and not folder.name.startswith(".") else None
            if icd is not None:
                found[folder.name] = icd
    return found


def resolve(spec: str, where: str = "--driver") -> Path:
    """The ICD json named by `spec`: "system", a project driver's name, an ICD json, or a driver folder."""
    spec = spec.strip()
    if spec == SYSTEM:
        icd = system_icd()
        if icd is None:
            raise InputError(f"{where}: no system lavapipe ICD in {SYSTEM_ICD_DIR} "
                             "(install mesa-vulkan-drivers)", file="command line")
        return icd
    project = installed()
    if spec in project:
        return project[spec]
    path = Path(spec).expanduser()
    if path.is_dir():
        icd = _icd_in(path) or lavapipe_icd(path)
        if icd is not None:
            return icd.resolve()
    elif path.is_file() and path.suffix == ".json":
        return path.resolve()
    names = ", ".join([SYSTEM, *project]) if project else SYSTEM
    hint = "" if project else " (scripts/drivers.sh installs mesa-25.0)"
    raise InputError(f"{where}: '{spec}' is neither a driver name ({names}){hint} nor an ICD json or driver folder",
                     file="command line")


def select(spec: str | None, where: str = "--driver") -> None:
    """Point the loader at the driver `spec` names; with None, at RENDERER_DRIVER, else keep the loader's
    own variables, else the system driver. Call before the first Vulkan instance of the process."""
    if spec is None and os.environ.get("RENDERER_DRIVER"):
        spec, where = os.environ["RENDERER_DRIVER"], "RENDERER_DRIVER"
    if spec is not None:
        icd = str(resolve(spec, where))
    elif any(os.environ.get(v) for v in LOADER_VARIABLES):
        return
    else:
        system = system_icd()
        if system is None:
            return  # let the loader search; the device check reports what it found
        icd = str(system)
    for variable in LOADER_VARIABLES:
        os.environ[variable] = icd
    if spec is not None:
        # Subprocesses (tests, batch workers) and later selections see the same choice.
        os.environ["RENDERER_DRIVER"] = icd


def in_use() -> Path | None:
    """The ICD json the loader reads (the first file of its variable), or None when it searches itself."""
    for variable in LOADER_VARIABLES:
        value = os.environ.get(variable)
        if value:
            return Path(value.split(os.pathsep)[0])
    return None


def describe() -> dict:
    """{"driver": name, "driver_icd": path}: "system", a project driver's name, or "custom"."""
    icd = in_use()
    if icd is None:
        return {"driver": "loader default", "driver_icd": None}
    resolved = icd.resolve() if icd.exists() else icd
    name = "custom"
    system = system_icd()
    if system is not None and system.resolve() == resolved:
        name = SYSTEM
    else:
        for project_name, project_icd in installed().items():
            if project_icd.resolve() == resolved:
                name = project_name
    return {"driver": name, "driver_icd": str(icd)}


def add_option(parser) -> None:
    parser.add_argument("--driver", metavar="NAME|PATH",
                        help="lavapipe to use: 'system' (default), a project driver from .drivers/ "
                             "(renderer info lists them), or an ICD json; also RENDERER_DRIVER")


def suite_icds() -> list[Path]:
    """The ICDs the whole suite runs on (scripts/test.sh): the system's lavapipe, then each project driver."""
    system = system_icd()
    return ([system] if system is not None else []) + list(installed().values())


def main(argv=None) -> int:
    """`python -m renderer.drivers --suite-icds`: one ICD path a line, for shell scripts."""
    import sys

    args = sys.argv[1:] if argv is None else argv
    if args != ["--suite-icds"]:
        print("usage: python -m renderer.drivers --suite-icds", file=sys.stderr)
        return 2
    for icd in suite_icds():
        print(icd)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
