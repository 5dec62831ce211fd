"""The multi-platform FMUs: binaries for linux64, win64 and aarch64-linux.

The binaries themselves are tested by `cargo xtask test` (the C-ABI suites
under Wine and qemu-user); here the archives are checked as an importer sees
them: fmpy validates them, finds the platforms, and the packaged
modelDescription.xml and documentation name exactly the platforms held.
"""

import pathlib
import re
import zipfile

import fmpy
import fmpy.validation
import pytest
from lxml import etree

import fmus

# The FMI 2.0.4 folder, the FMI 3.0 tuple, the binary's suffix and the file's leading bytes.
PLATFORMS = {
    "linux64": ("x86_64-linux", ".so", b"\x7fELF"),
    "win64": ("x86_64-windows", ".dll", b"MZ"),
    "aarch64-linux": ("aarch64-linux", ".so", b"\x7fELF"),
}
# ELF e_machine (offset 18, little endian): x86-64 62, AArch64 183; PE machine 0x8664.
ELF_MACHINE = {"linux64": 62, "aarch64-linux": 183}
# Every FMU `cargo xtask fmu` writes (fmus.toml): (model identifier, FMI version).
FMUS = [(name, version) for version in ("2.0", "3.0") for name in fmus.names(version)]


def folder(platform, version):
    """The folder under binaries/ of an FMI 2.0 platform name in an FMU of `version`."""
    return platform if version == "2.0" else PLATFORMS[platform][0]


@pytest.fixture(scope="session", params=FMUS, ids=[f"{m}-{v}" for m, v in FMUS])
def fmu(request, fmu_file):
    identifier, version = request.param
    return identifier, version, fmu_file(identifier, version)


def binaries(path):
    with zipfile.ZipFile(path) as zf:
        return {name: zf.read(name) for name in zf.namelist() if name.startswith("binaries/")}


def test_fmpy_validates_the_multi_platform_fmu(fmu):
    _, version, path = fmu
    assert fmpy.validation.validate_fmu(path) == []
    md = fmpy.read_model_description(path, validate=True)
    assert md.fmiVersion == version


def test_fmpy_finds_the_x86_64_platforms(fmu):
    # fmpy 0.3.32 knows no aarch64 Linux platform name: supported_platforms
    # reports only the folders it has names for (docs/platforms.md), by their
    # FMI 2.0 names also for the FMI 3.0 tuples.
    _, _, path = fmu
    assert sorted(fmpy.supported_platforms(path)) == ["linux64", "win64"]


def test_the_archive_holds_one_binary_per_platform_and_nothing_else(fmu):
    identifier, version, path = fmu
    found = binaries(path)
    expected = {f"binaries/{folder(p, version)}/{identifier}{s}": p for p, (_, s, _) in PLATFORMS.items()}
    assert sorted(found) == sorted(expected)
    for name, platform in expected.items():
        data, magic = found[name], PLATFORMS[platform][2]
        assert data.startswith(magic), platform
        if platform in ELF_MACHINE:
            assert int.from_bytes(data[18:20], "little") == ELF_MACHINE[platform], platform
        else:
            pe = int.from_bytes(data[0x3C:0x40], "little")
            assert data[pe : pe + 4] == b"PE\0\0"
            assert int.from_bytes(data[pe + 4 : pe + 6], "little") == 0x8664
    with zipfile.ZipFile(path) as zf:
        names = zf.namelist()
    # The test-only Wine stand-in is never packed.
    assert not any("bcryptprimitives" in n.lower() for n in names), names
    assert sorted(n for n in names if not n.startswith("binaries/")) == [
        "documentation/index.html",
        "modelDescription.xml",
        "resources/modelDescription.xml",
    ]


def test_an_fmi3_fmu_holds_the_binaries_of_its_fmi2_twin():
    # One library exports both interfaces: the FMI 3.0 FMU packs the same bytes.
    assert "QuarterCar" in fmus.names("3.0")
    for identifier in fmus.names("3.0"):
        two, three = binaries(fmus.fmu_file(identifier)), binaries(fmus.fmu_file(identifier, "3.0"))
        for platform, (tuple_, suffix, _) in PLATFORMS.items():
            a = two[f"binaries/{platform}/{identifier}{suffix}"]
            assert a == three[f"binaries/{tuple_}/{identifier}{suffix}"], (identifier, platform)


def u(data, offset, size):
    return int.from_bytes(data[offset : offset + size], "little")


def elf_section_names(data):
    """Section names of a 64-bit little-endian ELF file."""
    shoff, shentsize, shnum, shstrndx = u(data, 0x28, 8), u(data, 0x3A, 2), u(data, 0x3C, 2), u(data, 0x3E, 2)
    headers = [data[shoff + i * shentsize : shoff + (i + 1) * shentsize] for i in range(shnum)]
    strtab = u(headers[shstrndx], 0x18, 8)
    names = []
    for h in headers:
        start = strtab + u(h, 0, 4)
        names.append(data[start : data.index(b"\0", start)].decode())
    return names


def pe_section_names(data):
    """Section names of a PE file (long names "/n" from the COFF string table)."""
    pe = u(data, 0x3C, 4)
    count, optional = u(data, pe + 6, 2), u(data, pe + 20, 2)
    strings = u(data, pe + 12, 4) + 18 * u(data, pe + 16, 4)
    names = []
    for i in range(count):
        raw = data[pe + 24 + optional + 40 * i :][:8].rstrip(b"\0").decode()
        if raw.startswith("/"):
            start = strings + int(raw[1:])
            raw = data[start : data.index(b"\0", start)].decode()
        names.append(raw)
    return names


def test_binaries_have_no_debug_information(fmu):
    _, _, path = fmu
    for name, data in binaries(path).items():
        sections = pe_section_names(data) if name.endswith(".dll") else elf_section_names(data)
        assert ".text" in sections, (name, sections)
        assert not [s for s in sections if s.startswith((".debug", ".zdebug"))], (name, sections)


def test_the_unstripped_library_has_debug_sections_so_the_check_can_fail():
    # The release profile keeps debug = 1: its library must show .debug_* sections.
    library = pathlib.Path(__file__).resolve().parents[2] / "target" / "release" / "libquartercar.so"
    if not library.is_file():
        pytest.fail(f"{library} is missing; run `cargo xtask fmu`")
    assert any(s.startswith(".debug") for s in elf_section_names(library.read_bytes()))


def test_model_description_and_documentation_name_the_platforms(fmu):
    _, version, path = fmu
    with zipfile.ZipFile(path) as zf:
        xml = zf.read("modelDescription.xml")
        assert zf.read("resources/modelDescription.xml") == xml
        html = zf.read("documentation/index.html").decode()
    # The documentation is generated from this FMU's own description.
    assert f"— FMI {version} FMU</title>" in html
    assert f"<th>FMI version</th><td><code>{version}</code>" in html
    root = etree.fromstring(xml)
    if version == "2.0":
        tools = root.findall("VendorAnnotations/Tool")
        assert [t.get("name") for t in tools] == ["QuarterCar"]
        named = tools[0].findall("Platforms/Platform")
    else:
        notes = root.findall("Annotations/Annotation")
        assert [a.get("type") for a in notes] == ["org.quartercar.platforms"]
        named = notes[0].findall("Platforms/Platform")
    assert sorted(p.get("name") for p in named) == sorted(folder(p, version) for p in PLATFORMS)
    listed = re.findall(r"<li><code>([^<]+)</code>", html.split('id="platforms"', 1)[1])
    assert sorted(listed) == sorted(folder(p, version) for p in PLATFORMS)
