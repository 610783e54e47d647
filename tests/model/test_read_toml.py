"""model.kinds.read_toml keeps parsed files (a reproduce run reads the same few hundreds of
times): what it returns must still behave as a fresh parse."""

from tavc_sched.model.kinds import read_toml


def test_a_changed_result_does_not_change_the_next_read(tmp_path):
    path = tmp_path / "m.toml"
    path.write_text('[robots]\ncount = 3\nnames = ["a", "b"]\n', encoding="utf-8")
    first = read_toml(path)
    first["robots"]["count"] = 99
    first["robots"]["names"].append("c")
    assert read_toml(path) == {"robots": {"count": 3, "names": ["a", "b"]}}


def test_an_edited_file_is_read_again(tmp_path):
    path = tmp_path / "m.toml"
    path.write_text("x = 1\n", encoding="utf-8")
    assert read_toml(path) == {"x": 1}
    path.write_text("x = 2\n", encoding="utf-8")
    assert read_toml(path) == {"x": 2}


def test_two_files_with_the_same_text_are_two_mappings(tmp_path):
    a, b = tmp_path / "a.toml", tmp_path / "b.toml"
    for p in (a, b):
        p.write_text("[t]\nv = [1]\n", encoding="utf-8")
    first, second = read_toml(a), read_toml(b)
    assert first == second and first is not second and first["t"]["v"] is not second["t"]["v"]
