"""Archives unpacked within bounds (orchestration/fmi/bounded.py): an SSP archive unpacks
only the FMUs its components name; a member that would inflate past the limit (declared,
or counted while streaming) is refused in one line naming the archive and the member,
before it fills the disk; errors name members, not temporary folders."""
import time
import zipfile

import pytest

from heli_cosim.cli.main import main
from heli_cosim.fmi import bounded

MB = 1024 ** 2


def cli(capsys, *args):
    code = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def archive(tmp_path_factory):
    path = tmp_path_factory.mktemp("bounds") / "square.ssp"
    assert main(["export-ssp", str(path), "--mission", "square", "--native",
                 "--stop-time", "1"]) == 0
    return path


def rewritten(source, target, change):
    """A copy of zip ``source`` with ``change(name, data)`` -> data (None drops the
    member), and what ``change(None, None)`` adds."""
    with zipfile.ZipFile(source) as z, zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as out:
        for info in z.infolist():
            data = change(info.filename, z.read(info))
            if data is not None:
                out.writestr(info.filename, data)
        for name, data in (change(None, None) or {}).items():
            out.writestr(name, data)
    return target


def plant_member(archive):
    with zipfile.ZipFile(archive) as z:
        return next(n for n in z.namelist() if n.endswith(".fmu") and "Plant" in n)


def with_bomb_in_plant(archive, tmp_path, size):
    plant = plant_member(archive)
    with zipfile.ZipFile(archive) as z:
        (tmp_path / "plant.fmu").write_bytes(z.read(plant))
    fmu = rewritten(tmp_path / "plant.fmu", tmp_path / "bomb.fmu",
                    lambda n, d: d if n else {"resources/zeros.bin": bytes(size)})
    data = fmu.read_bytes()
    return rewritten(archive, tmp_path / "bomb.ssp",
                     lambda n, d: (data if n == plant else d) if n else None), plant


def test_the_limit_is_read_from_the_option_and_the_environment(monkeypatch, capsys):
    monkeypatch.delenv(bounded.ENVIRONMENT, raising=False)
    assert bounded.limit() == bounded.DEFAULT_LIMIT == 2 * 1024 ** 3
    monkeypatch.setenv(bounded.ENVIRONMENT, "3M")
    assert bounded.limit() == 3 * MB
    code, _, err = cli(capsys, "validate", "--system", "x.ssp", "--max-unpacked-size", "lots")
    assert code == 2 and err.count("\n") == 1 and "--max-unpacked-size lots" in err


def test_only_what_the_system_uses_is_unpacked(archive, tmp_path, monkeypatch, capsys):
    """A 64 MB member no component names: not unpacked, so a 2 MB limit does not stop
    the run; the FMUs are unpacked."""
    padded = rewritten(archive, tmp_path / "padded.ssp",
                       lambda n, d: d if n else {"resources/unused.bin": bytes(64 * MB)})
    from heli_cosim.ssp.archive import read_ssp
    monkeypatch.setenv(bounded.ENVIRONMENT, "2M")
    work = tmp_path / "work"
    system, _ = read_ssp(padded, work)
    assert not (work / "resources" / "unused.bin").exists()
    assert sorted(p.name for p in (work / "resources").iterdir()) == \
        sorted(p.name for p in system.components.values())
    code, out, err = cli(capsys, "run", "--system", padded, "--stop-time", "0.5",
                         "--out", tmp_path / "out.csv", "--max-unpacked-size", "2M")
    assert code == 0, err


def test_a_bomb_in_an_archives_fmu_is_refused_naming_the_member(archive, tmp_path, capsys,
                                                                  monkeypatch):
    bomb, plant = with_bomb_in_plant(archive, tmp_path, 40 * MB)
    monkeypatch.delenv(bounded.ENVIRONMENT, raising=False)
    code, _, err = cli(capsys, "run", "--system", bomb, "--stop-time", "0.5",
                       "--out", tmp_path / "out.csv", "--max-unpacked-size", "16M")
    assert code == 2
    line = err.strip()
    assert "\n" not in line and "Traceback" not in err
    assert f"bomb.ssp: {plant}: resources/zeros.bin: unpacks to more than" in line
    assert "heli_cosim_ssp_" not in line and "/tmp" not in line


def test_a_bomb_member_of_the_ssp_itself_is_refused(archive, tmp_path, monkeypatch):
    """A component's FMU that is itself the bomb: refused by its declared size, the
    folder left empty of it."""
    plant = plant_member(archive)
    bomb = rewritten(archive, tmp_path / "big.ssp",
                     lambda n, d: (bytes(40 * MB) if n == plant else d) if n else None)
    monkeypatch.setenv(bounded.ENVIRONMENT, "16M")
    from heli_cosim.ssp.archive import read_ssp
    with pytest.raises(bounded.ArchiveError, match=f"big.ssp: {plant}: unpacks to more"):
        read_ssp(bomb, tmp_path / "work")
    assert not (tmp_path / "work" / plant).exists()


def test_a_lying_declared_size_is_caught_while_streaming(tmp_path, monkeypatch):
    """Declared 1 KB, inflating to 8 MB: the bytes counted (or zipfile's own length and
    CRC check) refuse it, naming the member."""
    path = tmp_path / "liar.fmu"
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("modelDescription.xml", "<fmiModelDescription/>")
        z.writestr("resources/zeros.bin", bytes(8 * MB))
    data = bytearray(path.read_bytes())
    with zipfile.ZipFile(path) as z:
        info = z.getinfo("resources/zeros.bin")
    real = (8 * MB).to_bytes(4, "little")
    assert data.count(real) == 2          # local header and central directory entry
    data[:] = data.replace(real, (1024).to_bytes(4, "little"))
    path.write_bytes(bytes(data))
    monkeypatch.setenv(bounded.ENVIRONMENT, "1M")
    with pytest.raises(bounded.ArchiveError, match="liar.fmu.*resources/zeros.bin"):
        bounded.extract(path, tmp_path / "out")
    assert info.file_size == 8 * MB


def test_an_fmu_without_a_description_is_named_inside_the_archive(archive, tmp_path, capsys):
    plant = plant_member(archive)
    with zipfile.ZipFile(archive) as z:
        (tmp_path / "plant.fmu").write_bytes(z.read(plant))
    empty = rewritten(tmp_path / "plant.fmu", tmp_path / "empty.fmu",
                      lambda n, d: None if n == "modelDescription.xml" else d if n else None)
    data = empty.read_bytes()
    broken = rewritten(archive, tmp_path / "broken.ssp",
                       lambda n, d: (data if n == plant else d) if n else None)
    code, out, err = cli(capsys, "run", "--system", broken, "--stop-time", "0.5",
                         "--out", tmp_path / "out.csv")
    assert code == 2 and "Traceback" not in err, out + err
    assert f"broken.ssp: {plant}: no modelDescription.xml" in err.strip().splitlines()[-1]


def test_a_real_one_and_a_half_gigabyte_bomb_is_refused_at_once(tmp_path, monkeypatch):
    """1.5 GB of zeros, about 1.5 MB compressed (written streaming), against a 1 GB
    limit: refused in well under a second, nothing of it written."""
    path = tmp_path / "zeros.fmu"
    chunk = bytes(64 * MB)
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED, compresslevel=1) as z:
        z.writestr("modelDescription.xml", "<fmiModelDescription/>")
        with z.open("resources/zeros.bin", "w", force_zip64=True) as member:
            for _ in range(24):
                member.write(chunk)
    assert path.stat().st_size < 16 * MB
    monkeypatch.setenv(bounded.ENVIRONMENT, "1G")
    started = time.perf_counter()
    with pytest.raises(bounded.ArchiveError, match=r"zeros.fmu: resources/zeros.bin: unpacks "
                                                   r"to more than 1073741824 bytes"):
        bounded.extract(path, tmp_path / "out")
    assert time.perf_counter() - started < 1.0
    assert not (tmp_path / "out" / "resources" / "zeros.bin").exists()


def test_a_bomb_within_the_size_limit_is_refused_by_its_ratio(archive, tmp_path, capsys,
                                                             monkeypatch):
    """64 MB of zeros in the plant FMU (64 kB packed, 1000:1), under the default 2 GiB
    limit: refused by its expansion, naming the archive, the FMU and the member, exit 2,
    nothing of it left in the cache; with an explicit limit (a trusted file) it runs."""
    bomb, plant = with_bomb_in_plant(archive, tmp_path, 64 * MB)
    monkeypatch.delenv(bounded.ENVIRONMENT, raising=False)
    cache = tmp_path / "cache"
    monkeypatch.setenv("HELI_COSIM_CACHE", str(cache))
    code, _, err = cli(capsys, "run", "--system", bomb, "--stop-time", "0.5",
                       "--out", tmp_path / "out")
    assert code == 2 and err.count("\n") == 1, err
    assert f"bomb.ssp: {plant}: resources/zeros.bin: expands to more than" in err
    assert f"over {bounded.RATIO} times its compressed size" in err
    assert not [p for p in cache.rglob("*") if p.is_file() and p.stat().st_size > MB]
    assert not list(cache.rglob("*.partial"))
    code, _, err = cli(capsys, "run", "--system", bomb, "--stop-time", "0.5",
                       "--out", tmp_path / "trusted", "--max-unpacked-size", "1G")
    assert code == 0, err


def test_real_members_stay_within_the_ratio(archive):
    """Our FMUs' members (binaries, XML, Python sources): far below the ratio."""
    import io
    with zipfile.ZipFile(archive) as ssp:
        for name in ssp.namelist():
            if name.endswith(".fmu"):
                with zipfile.ZipFile(io.BytesIO(ssp.read(name))) as fmu:
                    for info in fmu.infolist():
                        if info.compress_size:
                            assert info.file_size < bounded.RATIO / 4 * info.compress_size
