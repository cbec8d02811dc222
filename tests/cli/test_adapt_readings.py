"""Segment (W) read off the experience E_t (tinydsm adapt's experience_back), on made-up series."""

from tinydsm.cli.commands.adapt import RESPONSE_MIN, experience_back

T = [0.5 * k for k in range(40)]  # a reading every half minute, 0 to 19.5 min
AT = 6.5


def series(level: dict[float, int], start: int = 5) -> list[int]:
    """E_t at each of T's times: ``start`` until the first key, then each key's value from it on."""
    out, e = [], start
    for t in T:
        e = level.get(t, e)
        out.append(e)
    return out


def test_w_is_the_time_until_e_is_back_at_its_level_before_the_load():
    assert experience_back(T, series({7.0: 3, 9.0: 4, 12.5: 5}), AT) == 12.5 - AT


def test_w_is_zero_when_e_does_not_fall_after_the_load():
    assert experience_back(T, series({}), AT) == 0.0
    # a fall after RESPONSE_MIN is not the load's
    assert experience_back(T, series({AT + RESPONSE_MIN + 0.5: 4}), AT) == 0.0


def test_w_is_none_when_e_never_comes_back():
    assert experience_back(T, series({7.0: 4}), AT) is None


def test_the_level_is_the_one_just_before_the_load_not_the_highest():
    # E was 5, fell to 4 before the load by itself, fell to 3 under it: back at 4 counts
    assert experience_back(T, series({4.0: 4, 7.0: 3, 10.0: 4}), AT) == 10.0 - AT


def test_the_drop_column_says_the_window_the_run_had_after_a_late_load(tmp_path, capsys):
    from tinydsm.cli import main

    assert main(["adapt", "--seeds", "1", "--minutes", "1", "--at", "0.5", "--workers", "1",
                 "--out", str(tmp_path / "a")]) == 0
    header = capsys.readouterr().out.splitlines()[0]
    assert "| mean drop within 0.5 min |" in header, header


def test_the_summary_explains_every_column_of_its_table(tmp_path, capsys):
    from tinydsm.cli import main

    out = tmp_path / "a"
    assert main(["adapt", "--seeds", "1", "--minutes", "1", "--at", "0.5", "--workers", "1", "--out", str(out)]) == 0
    text = (out / "summary.md").read_text()
    header = next(line for line in text.splitlines() if line.startswith("| skill"))
    legend = text.split("\n\n")[3]  # the paragraph after the table
    for c in [c.strip() for c in header.strip("|").split("|")][1:]:
        assert f"{c}: " in legend, c
