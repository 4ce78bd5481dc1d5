"""A corrupted or foreign campaign.sqlite (issue 26 item 5): a one-line refusal before any cell runs,
and the file is left exactly as it was."""
from __future__ import annotations

import os
import sqlite3
import subprocess
import sys
import textwrap

import pytest

from hil.campaign.store import DB_NAME, Store, StoreError


def _real_db(d):
    with Store(d) as s:
        s.conn.execute("INSERT INTO meta (key, value) VALUES ('note', ?)", ("x" * 20000,))   # several pages
    return (d / DB_NAME).read_bytes()


#: a `runs` table of another program's
FOREIGN_RUNS = "CREATE TABLE runs (cell_id TEXT PRIMARY KEY, result TEXT)"


def _sqlite(path, sql: str) -> bytes:
    """The bytes of a new SQLite file at ``path`` after ``sql``."""
    c = sqlite3.connect(path)
    c.execute(sql)
    c.commit()
    c.close()
    return path.read_bytes()


def _variants(tmp_path):
    src = tmp_path / "src"
    data = _real_db(src)
    for f in src.glob(DB_NAME + "-*"):
        f.unlink()
    page = 4096
    yield "truncated", data[: len(data) // 2 + 100]
    yield "zeroed page", data[:page] + bytes(page) + data[2 * page:]
    yield "garbage header", b"not a database at all\n" * 50
    yield "text file", b"cell_id,outcome\nabc,PASS\n"
    yield "another database", _sqlite(tmp_path / "foreign.sqlite", "CREATE TABLE customers (id INTEGER, name TEXT)")
    yield "another schema", _sqlite(tmp_path / "other.sqlite", FOREIGN_RUNS)
    newer = tmp_path / "newer"
    _real_db(newer)
    c = sqlite3.connect(newer / DB_NAME)
    c.execute("UPDATE meta SET value='99' WHERE key='schema'")
    c.commit()
    c.close()
    for f in newer.glob(DB_NAME + "-*"):
        f.unlink()
    yield "another schema version", (newer / DB_NAME).read_bytes()


def test_every_damaged_or_foreign_database_is_refused_untouched(tmp_path):
    seen = 0
    for name, blob in _variants(tmp_path):
        d = tmp_path / name.replace(" ", "_")
        d.mkdir()
        (d / DB_NAME).write_bytes(blob)
        with pytest.raises(StoreError) as err:
            Store(d)
        msg = str(err.value)
        assert "\n" not in msg and str(d / DB_NAME) in msg, (name, msg)
        assert (d / DB_NAME).read_bytes() == blob, name          # nothing written to it
        seen += 1
    assert seen == 7


def test_a_locked_database_is_a_refusal_after_the_busy_timeout(tmp_path):
    _real_db(tmp_path)
    holder = subprocess.Popen([sys.executable, "-c", textwrap.dedent(f"""
        import sqlite3, sys, time
        c = sqlite3.connect({str(tmp_path / DB_NAME)!r}, isolation_level=None)
        c.execute("BEGIN EXCLUSIVE")
        print("locked", flush=True)
        time.sleep(30)
    """)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        with pytest.raises(StoreError, match="locked"):
            Store(tmp_path, busy_timeout_s=0.3)
    finally:
        holder.kill()
        holder.wait()


def test_hil_campaign_on_a_foreign_database_exits_2_before_any_cell(repo, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    before = _sqlite(out / DB_NAME, FOREIGN_RUNS)
    res = subprocess.run([sys.executable, "-m", "hil.cli", "campaign", str(repo / "fixtures/campaigns/example.yaml"),
                          "--out", str(out), "--workers", "1"], cwd=repo, capture_output=True, text=True, timeout=120)
    assert res.returncode == 2, res.stderr
    err = res.stderr.strip().splitlines()
    assert len(err) == 1 and "another schema" in err[0] and "Traceback" not in res.stderr
    assert (out / DB_NAME).read_bytes() == before
    assert not [p for p in out.rglob("report.json")]         # no cell ran


@pytest.mark.skipif(os.geteuid() == 0, reason="running as root: a read-only file can still be written")
def test_a_read_only_database_is_refused(tmp_path):
    _real_db(tmp_path)
    os.chmod(tmp_path / DB_NAME, 0o444)
    with pytest.raises(StoreError):
        Store(tmp_path)


def test_a_database_path_that_cannot_be_opened_is_one_line(tmp_path):
    (tmp_path / DB_NAME).mkdir()                              # a directory where the file should be
    with pytest.raises(StoreError, match="cannot use it as the campaign database"):
        Store(tmp_path)


def test_another_schema_names_the_tables_that_differ_and_only_those(tmp_path):
    d = tmp_path / "db"
    _real_db(d)
    c = sqlite3.connect(d / DB_NAME)
    c.execute("ALTER TABLE runs ADD COLUMN extra TEXT")      # runs differs; meta and measurements do not
    c.commit()
    c.close()
    with pytest.raises(StoreError, match=r"tables runs differ\)"):
        Store(d)


def test_damage_only_quick_check_finds_is_refused_as_damaged(tmp_path):
    """A file SQLite opens and reads the schema of, whose damage only PRAGMA quick_check reports (an
    overflow page's next-page pointer cut): refused, "damaged" and quick_check's first words."""
    import struct
    data = _real_db(tmp_path / "src")
    for f in (tmp_path / "src").glob(DB_NAME + "-*"):
        f.unlink()
    data, page = (tmp_path / "src" / DB_NAME).read_bytes(), 4096
    for k in range(1, len(data) // page):         # the first page whose cut pointer only quick_check sees
        blob = bytearray(data)
        blob[k * page:k * page + 4] = struct.pack(">I", 0)
        probe = tmp_path / f"probe{k}.sqlite"
        probe.write_bytes(bytes(blob))
        c = sqlite3.connect(probe)
        try:
            found = c.execute("PRAGMA quick_check").fetchone()[0]
        except sqlite3.Error:
            found = "ok"                           # refused before quick_check: not this case
        finally:
            c.close()
        if found != "ok" and "overflow list length" in found:
            break
    else:
        pytest.skip("no page whose damage only quick_check reports in this SQLite's layout")
    d = tmp_path / "db"
    d.mkdir()
    (d / DB_NAME).write_bytes(bytes(blob))
    with pytest.raises(StoreError, match=r"\(damaged: \*\*\* in database main \*\*\*"):
        Store(d)
    assert (d / DB_NAME).read_bytes() == bytes(blob)


def test_the_store_waits_30_s_for_a_locked_database_by_default(tmp_path):
    """A second driver's store waits up to 30 s for the first's write lock before it is refused (a
    cell's insert takes milliseconds; a shorter wait refuses a busy campaign, a longer one hangs)."""
    with Store(tmp_path) as s:
        assert s.conn.execute("PRAGMA busy_timeout").fetchone()[0] == 30000


@pytest.mark.parametrize("change", ["an older schema version", "a renamed column", "a dropped column"])
def test_an_older_schema_version_or_a_renamed_column_is_refused(tmp_path, change):
    # found by make mutate: only a newer version (99) and an added column were tried; a version
    # compared with '>' and columns compared by their types instead of their names passed
    d = tmp_path / "db"
    _real_db(d)
    c = sqlite3.connect(d / DB_NAME)
    if change == "an older schema version":
        c.execute("UPDATE meta SET value='0' WHERE key='schema'")
    elif change == "a renamed column":
        c.execute("ALTER TABLE runs RENAME COLUMN report TO report_path")    # same type, another name
    else:
        c.execute("ALTER TABLE runs DROP COLUMN report")                     # fewer columns: named too
    c.commit()
    c.close()
    with pytest.raises(StoreError, match="schema version '0'" if "version" in change else "tables runs differ"):
        Store(d)


def test_the_store_creates_its_directory_with_its_parents(tmp_path):
    with Store(tmp_path / "a" / "b" / "c") as s:
        assert s.path == tmp_path / "a" / "b" / "c" / DB_NAME and s.path.exists()


def test_another_databases_tables_are_named_in_at_most_60_characters(tmp_path):
    """A foreign database with many tables: the one-line refusal lists them, cut to 60 characters."""
    d = tmp_path / "db"
    d.mkdir()
    c = sqlite3.connect(d / DB_NAME)
    for k in range(30):
        c.execute(f"CREATE TABLE customers_{k:02d} (id INTEGER)")
    c.commit()
    c.close()
    names = ", ".join(sorted(f"customers_{k:02d}" for k in range(30)))
    with pytest.raises(StoreError) as err:
        Store(d)
    assert f"(another database (tables {names[:60]}))" in str(err.value)
