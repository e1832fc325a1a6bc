"""Bad FMU files get errors that name the problem."""
from __future__ import annotations

import warnings
import zipfile

import pytest

from conftest import built_fmu
from fmi_adapter import FMIAdapter, FMUFileError, FMUValidationWarning

DELAY2 = built_fmu("fmi_adapter", "fmus/fmi2/TransportDelay.fmu")


def repack(src: str, dst, drop_prefix: str = "", edit=None, extra: dict | None = None):
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            if drop_prefix and item.filename.startswith(drop_prefix):
                continue
            data = zin.read(item.filename)
            if edit and item.filename == "modelDescription.xml":
                data = edit(data.decode()).encode()
            zout.writestr(item, data)
        for name, data in (extra or {}).items():
            zout.writestr(name, data)
    return str(dst)


def test_missing_file():
    with pytest.raises(FMUFileError, match="FMU file not found: /no/such.fmu"):
        FMIAdapter("/no/such.fmu")


def test_not_a_zip(tmp_path):
    bad = tmp_path / "bad.fmu"
    bad.write_text("hello")
    with pytest.raises(FMUFileError, match=r"bad.fmu is not an FMU: not a zip archive"):
        FMIAdapter(str(bad))


def test_no_model_description(tmp_path):
    path = repack(DELAY2, tmp_path / "nomd.fmu", drop_prefix="modelDescription.xml")
    with pytest.raises(FMUFileError, match="has no modelDescription.xml"):
        FMIAdapter(path)


def test_no_binary_for_this_platform_names_the_ones_it_has(tmp_path):
    path = repack(DELAY2, tmp_path / "win.fmu", drop_prefix="binaries/",
                  extra={"binaries/win64/TransportDelay.dll": b"MZ"})
    with pytest.raises(FMUFileError, match=r"no binary for this platform \(linux64\); "
                                           r"binaries it has: win64.*C sources"):
        FMIAdapter(path)


@pytest.mark.parametrize("description", [
    # a whole FMI 1.0 co-simulation description, and a bare root element
    '<fmiModelDescription fmiVersion="1.0" modelName="F" modelIdentifier="F" guid="{1}" '
    'numberOfContinuousStates="0" numberOfEventIndicators="0"><Implementation>'
    '<CoSimulation_StandAlone><Capabilities/></CoSimulation_StandAlone></Implementation>'
    '</fmiModelDescription>',
    '<fmiModelDescription fmiVersion="1.0" modelName="F"/>'])
def test_an_fmi_1_fmu_is_named_by_its_version(description, tmp_path):
    path = tmp_path / "old.fmu"
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("modelDescription.xml", '<?xml version="1.0"?>\n' + description)
    with warnings.catch_warnings(record=True) as seen, pytest.raises(
            FMUFileError, match=r"old.fmu is an FMI 1.0 FMU; FMI 2.0 and 3.0 are supported"):
        warnings.simplefilter("always")
        FMIAdapter(str(path))
    assert not [w for w in seen if issubclass(w.category, FMUValidationWarning)]


def test_interface_not_offered():
    with pytest.raises(FMUFileError, match="does not offer ModelExchange.*CoSimulation"):
        FMIAdapter(DELAY2, interface="ModelExchange")


def test_schema_problem_loads_with_one_warning(tmp_path):
    # An attribute the schema does not know: lxml's validation fails, the FMU runs.
    path = repack(DELAY2, tmp_path / "lax.fmu",
                  edit=lambda xml: xml.replace('generationTool=', 'exporterQuirk="1" generationTool='))
    with pytest.warns(FMUValidationWarning, match="lax.fmu.*schema.*exporterQuirk") as record:
        with FMIAdapter(path, 0.001) as a:
            a.exit_initialization_mode(0.0)
            a.do_steps_until(0.01)
            assert a.get_value("steps") == 10
    assert len([w for w in record if issubclass(w.category, FMUValidationWarning)]) == 1


DELAY3 = built_fmu("fmi_adapter", "fmus/fmi3/TransportDelay.fmu")
COSIM3 = ('<CoSimulation\n    modelIdentifier="TransportDelay"\n'
          '    canHandleVariableCommunicationStepSize="true"\n'
          '    canGetAndSetFMUState="true"\n    canSerializeFMUState="true"/>')


def test_scheduled_execution_only_is_named_as_such(tmp_path):
    # The Reference FMUs' Clocks offers only FMI 3.0's ScheduledExecution.
    path = repack(DELAY3, tmp_path / "clocks.fmu", edit=lambda xml: xml.replace(
        COSIM3, '<ScheduledExecution modelIdentifier="TransportDelay"/>'))
    with pytest.raises(FMUFileError, match=r"clocks.fmu offers only ScheduledExecution, which "
                                           r"the adapter does not run"):
        FMIAdapter(path, 0.001)


def test_an_fmu_without_any_interface(tmp_path):
    path = repack(DELAY3, tmp_path / "none.fmu", edit=lambda xml: xml.replace(COSIM3, ""))
    with pytest.raises(FMUFileError, match=r"none.fmu offers no interface at all"):
        FMIAdapter(path, 0.001)


def test_asking_for_scheduled_execution_says_it_is_not_run():
    with pytest.raises(FMUFileError, match=r"unknown FMI interface 'ScheduledExecution'.*"
                                           r"not run by the adapter"):
        FMIAdapter(DELAY3, interface="ScheduledExecution")


def test_a_binary_without_the_fmi_functions(tmp_path):
    # A real shared library, but not an FMU's: the maths library.
    with open("/usr/lib/x86_64-linux-gnu/libm.so.6", "rb") as f:
        data = f.read()
    path = repack(DELAY2, tmp_path / "nofmi.fmu", drop_prefix="binaries/",
                  extra={"binaries/linux64/TransportDelay.so": data})
    with pytest.raises(FMUFileError, match=r"nofmi.fmu: its binary "
                                           r"binaries/linux64/TransportDelay.so cannot be loaded"):
        FMIAdapter(path, 0.001)


def test_unpack_folders_of_a_killed_process_are_removed_by_the_next(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    # A process killed with -9 cannot remove its unpack folder: the next
    # FMIAdapter made in the same folder does, and leaves a live one's alone.
    child = subprocess.Popen(
        [sys.executable, "-c", "import fmi_adapter, sys, time; "
         f"a = fmi_adapter.FMIAdapter({DELAY2!r}, 0.001, tmp_path={str(tmp_path)!r}); "
         "print('up', flush=True); time.sleep(60)"],
        stdout=subprocess.PIPE, text=True)
    assert child.stdout is not None and child.stdout.readline() == "up\n"
    left = [p for p in tmp_path.iterdir() if p.name.startswith(f"fmi_adapter_{child.pid}_")]
    assert len(left) == 1
    own = tmp_path / f"fmi_adapter_{os.getpid()}_kept"
    own.mkdir()
    old_style = tmp_path / "fmi_adapter_abc123"     # no pid in its name: whose, unknown
    old_style.mkdir()
    os.kill(child.pid, signal.SIGKILL)
    child.wait()
    assert left[0].exists()
    with FMIAdapter(DELAY2, 0.001, tmp_path=str(tmp_path)):
        names = {p.name for p in tmp_path.iterdir()}
    assert left[0].name not in names
    assert own.exists() and old_style.exists()


def relabelled(version: str | None, tmp_path) -> str:
    """TransportDelay.fmu with its fmiVersion set to `version` (None: removed)."""
    import re
    attribute = "" if version is None else f'fmiVersion="{version}"'
    return repack(DELAY2, tmp_path / "relabelled.fmu",
                  edit=lambda text: re.sub(r'fmiVersion="[^"]*"', attribute, text, count=1))


NO_STANDARD = ("which no FMI standard uses; FMI 2.0 and 3.0 are supported "
               '(fmiVersion="2.0", "3.0"; FMI 2.0.x FMUs say "2.0")')


@pytest.mark.parametrize("version, message", [
    (None, ': modelDescription.xml has no fmiVersion attribute; FMI 2.0 and 3.0 are supported '
           '(fmiVersion="2.0", "3.0")'),
    ("", f": modelDescription.xml declares fmiVersion '', {NO_STANDARD}"),
    ("2.0.4", f": modelDescription.xml declares fmiVersion '2.0.4', {NO_STANDARD}"),
    ("2", f": modelDescription.xml declares fmiVersion '2', {NO_STANDARD}"),
    (" 1.0", f": modelDescription.xml declares fmiVersion ' 1.0', {NO_STANDARD}"),
    ("3.0-beta", " is an FMI 3.0-beta FMU, a pre-release of FMI 3.0 (its description differs "
                 "from the standard's); FMI 2.0 and 3.0 are supported"),
    ("4.0", " is an FMI 4.0 FMU; FMI 2.0 and 3.0 are supported")])
def test_an_fmi_version_no_standard_runs_here_is_named(version, message, tmp_path):
    # fmpy's words were "'NoneType' object has no attribute 'startswith'",
    # "Unsupported FMI version: 2.0.4", "'ScalarVariable'" (3.0-beta)
    path = relabelled(version, tmp_path)
    with pytest.raises(FMUFileError) as caught:
        FMIAdapter(path)
    assert str(caught.value) == path + message


@pytest.mark.parametrize("prefix, encoding", [(b"\xef\xbb\xbf", "utf-8"), (b"", "utf-16"),
                                              (b"", "iso-8859-1")])
def test_a_description_with_a_bom_or_another_encoding_loads(prefix, encoding, tmp_path):
    import re
    with zipfile.ZipFile(DELAY2) as archive:
        text = archive.read("modelDescription.xml").decode()
    text = re.sub(r"<\?xml[^>]*\?>", f'<?xml version="1.0" encoding="{encoding}"?>', text)
    path = repack(DELAY2, tmp_path / "encoded.fmu", drop_prefix="modelDescription.xml",
                  extra={"modelDescription.xml": prefix + text.encode(encoding)})
    assert FMIAdapter(path).model_description.fmiVersion == "2.0"
