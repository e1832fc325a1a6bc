"""Opening an FMU file: checks that name the problem, the model description,
the interface to run and the folder it is unpacked into.
"""
from __future__ import annotations

import os
import re
import shutil
import tempfile
import warnings
import zipfile
from dataclasses import dataclass

import fmpy
from fmpy.model_description import ModelDescription, ValidationError

from .errors import FMUFileError, FMUValidationWarning

CO_SIMULATION = "CoSimulation"
MODEL_EXCHANGE = "ModelExchange"
INTERFACES = (CO_SIMULATION, MODEL_EXCHANGE)
SCHEDULED_EXECUTION = "ScheduledExecution"


@dataclass
class OpenedFMU:
    """An FMU checked, described and unpacked into a folder of its own."""

    path: str
    model_description: ModelDescription
    interface: str           # CO_SIMULATION or MODEL_EXCHANGE
    model_identifier: str
    unzip_dir: str

    @property
    def fmi_major(self) -> int:
        """The FMI major version (2 or 3)."""
        return int(self.model_description.fmiVersion.split(".")[0])

    def remove(self) -> None:
        """Remove the unpacking folder."""
        shutil.rmtree(self.unzip_dir, ignore_errors=True)


def read_model_description(path: str) -> ModelDescription:
    """The model description, strictly validated if it can be, else leniently
    with one FMUValidationWarning that names the schema problems: FMUs from
    common exporters fail fmpy's strict validation yet run fine."""
    try:
        return fmpy.read_model_description(path, validate=True)
    except ValidationError as error:
        problems = "; ".join(str(p) for p in error.problems[:5]) or str(error)
        more = len(error.problems) - 5
        if more > 0:
            problems += f" (and {more} more)"
        warnings.warn(f"{path}: modelDescription.xml fails fmpy's schema validation "
                      f"({problems}); loading it anyway", FMUValidationWarning, stacklevel=3)
    except Exception as error:  # lxml or fmpy parse failure
        raise FMUFileError(f"{path}: modelDescription.xml cannot be read: {error}") from error
    try:
        return fmpy.read_model_description(path, validate=False)
    except Exception as error:
        raise FMUFileError(f"{path}: modelDescription.xml cannot be read: {error}") from error


NO_VERSION = object()  # declared_version: a root element without fmiVersion


def declared_version(path: str) -> str | object | None:
    """The fmiVersion attribute of the root element of `path`'s
    modelDescription.xml (NO_VERSION where the element has none); None if it
    cannot be read (the full parse says why)."""
    import xml.etree.ElementTree as ElementTree
    try:
        with zipfile.ZipFile(path) as archive, archive.open("modelDescription.xml") as xml:
            for _, element in ElementTree.iterparse(xml, events=("start",)):
                return element.get("fmiVersion", NO_VERSION)
    except (OSError, KeyError, zipfile.BadZipFile, ElementTree.ParseError):
        pass
    return None


SUPPORTED = "FMI 2.0 and 3.0 are supported"


def _check_version(path: str, version: str | object | None) -> None:
    """Refuse an fmiVersion other than FMI 2.0's "2.0" and FMI 3's "3.N"
    (fmpy reads any other as an FMU it cannot run, or fails in its parse
    with a message that does not say why). None: not read, left to fmpy."""
    if version is NO_VERSION:
        raise FMUFileError(f"{path}: modelDescription.xml has no fmiVersion attribute; "
                           f"{SUPPORTED} (fmiVersion=\"2.0\", \"3.0\")")
    if not isinstance(version, str):
        return
    if version == "2.0" or re.fullmatch(r"3\.\d+(\.\d+)?", version):
        return
    if re.fullmatch(r"\d+(\.\d+)*", version) and version.split(".")[0] not in ("2", "3"):
        raise FMUFileError(f"{path} is an FMI {version} FMU; {SUPPORTED}")
    if re.fullmatch(r"3\.\d+(\.\d+)?-.+", version):
        raise FMUFileError(f"{path} is an FMI {version} FMU, a pre-release of FMI 3.0 "
                           f"(its description differs from the standard's); {SUPPORTED}")
    raise FMUFileError(f"{path}: modelDescription.xml declares fmiVersion {version!r}, "
                       f"which no FMI standard uses; {SUPPORTED} (fmiVersion=\"2.0\", "
                       "\"3.0\"; FMI 2.0.x FMUs say \"2.0\")")


UNPACK_PREFIX = "fmi_adapter_"


def remove_orphaned_unpack_folders(tmp_path: str | None = None) -> list[str]:
    """Remove the unpack folders of processes that are gone; returns them.

    A folder ``fmi_adapter_<pid>_*`` of ours (same user) whose process no
    longer exists was left by a process killed before it could clean up. A
    folder whose pid is alive is kept, whoever has that pid now: a folder
    left a little longer is harmless, one removed under a running FMU is not.

    Args:
        tmp_path: the folder the unpack folders are made in (default: the
            system's temporary folder).
    """
    base = tmp_path or tempfile.gettempdir()
    removed: list[str] = []
    try:
        entries = list(os.scandir(base))
    except OSError:
        return removed
    for entry in entries:
        name = entry.name
        if not name.startswith(UNPACK_PREFIX):
            continue
        pid_text = name[len(UNPACK_PREFIX):].split("_", 1)[0]
        if not pid_text.isdigit():
            continue  # made before the pid was in the name: whose, we cannot tell
        try:
            if not entry.is_dir(follow_symlinks=False) or entry.stat().st_uid != os.getuid():
                continue
            os.kill(int(pid_text), 0)
        except ProcessLookupError:
            shutil.rmtree(entry.path, ignore_errors=True)
            removed.append(entry.path)
        except OSError:
            continue  # alive but not ours to signal, or gone from under us
    return removed


def open_fmu(path: str, interface: str | None = None, tmp_path: str | None = None) -> OpenedFMU:
    """Check `path`, read its model description, choose the interface and unpack it.

    Args:
        path: the .fmu file.
        interface: CO_SIMULATION, MODEL_EXCHANGE, or None for co-simulation
            where offered, else model exchange.
        tmp_path: the folder to create the unpacking folder in (default: the
            system's temporary folder).

    Raises:
        FMUFileError: missing file, not a zip, no modelDescription.xml, no
            binary for this platform, or the interface asked for not offered.
    """
    path = os.fspath(path)
    if not os.path.exists(path):
        raise FMUFileError(f"FMU file not found: {path}")
    if not os.path.isfile(path):
        raise FMUFileError(f"not a file: {path}")
    if not zipfile.is_zipfile(path):
        raise FMUFileError(f"{path} is not an FMU: not a zip archive")
    with zipfile.ZipFile(path) as archive:
        names = set(archive.namelist())
    if "modelDescription.xml" not in names:
        raise FMUFileError(f"{path} is not an FMU: it has no modelDescription.xml")

    # the version first, from the root element alone: an FMI 1.0 description
    # fails FMI 2/3 parsing with errors that do not say why
    _check_version(path, declared_version(path))
    md = read_model_description(path)
    _check_version(path, md.fmiVersion)
    offered = {CO_SIMULATION: md.coSimulation, MODEL_EXCHANGE: md.modelExchange}
    # FMI 3.0's third interface: the importer activates model partitions by
    # clocks; a stepping adapter has no clocks to give it.
    scheduled = getattr(md, "scheduledExecution", None) is not None
    if interface is not None and interface not in INTERFACES:
        raise FMUFileError(f"unknown FMI interface {interface!r}; use one of {INTERFACES}"
                           + (" (ScheduledExecution is not run by the adapter)"
                              if interface == SCHEDULED_EXECUTION else ""))
    have = [name for name, kind in offered.items() if kind is not None]
    if not have:
        if scheduled:
            raise FMUFileError(f"{path} offers only {SCHEDULED_EXECUTION}, which the adapter "
                               f"does not run (it runs {' and '.join(INTERFACES)})")
        raise FMUFileError(f"{path} offers no interface at all (neither "
                           f"{' nor '.join(INTERFACES)} in its modelDescription.xml)")
    if interface is None:
        interface = CO_SIMULATION if md.coSimulation else MODEL_EXCHANGE
    if offered[interface] is None:
        if scheduled:
            have.append(SCHEDULED_EXECUTION + ", which the adapter does not run")
        raise FMUFileError(f"{path} does not offer {interface} (it offers {', '.join(have)})")

    platform = fmpy.platform  # fmpy names FMI 3.0 platform tuples the same way
    platforms = [p for p in fmpy.supported_platforms(path) if p != "c-code"]
    if platform not in platforms:
        has = ", ".join(platforms) if platforms else "none"
        hint = (" It has C sources: 'python -m fmpy compile' can build one."
                if "c-code" in fmpy.supported_platforms(path) else "")
        raise FMUFileError(f"{path} has no binary for this platform ({platform}); "
                           f"binaries it has: {has}.{hint}")

    # Each instance gets its own folder: an FMU's binary may keep global
    # state per loaded library, and a library is loaded once per path. Its
    # name carries our pid, so that the folders of a process that could not
    # clean up (kill -9) are found and removed by the next one.
    remove_orphaned_unpack_folders(tmp_path)
    unzip_dir = tempfile.mkdtemp(prefix=f"{UNPACK_PREFIX}{os.getpid()}_", dir=tmp_path)
    try:
        fmpy.extract(path, unzipdir=unzip_dir)
    except Exception as error:
        shutil.rmtree(unzip_dir, ignore_errors=True)
        raise FMUFileError(f"{path} cannot be unpacked: {error}") from error
    return OpenedFMU(path, md, interface, offered[interface].modelIdentifier, unzip_dir)
