"""The agent cards shipped beside the trained agents are what ``python -m baselines.cards`` makes
from the recorded training metadata and the reference table: no card is stale or typed by hand."""
from __future__ import annotations

import pytest

from baselines import cards


def test_every_shipped_card_is_regenerated_exactly():
    results = cards._results(cards.RESULTS)
    folders = sorted(d for d in cards.TRAINED.iterdir() if d.is_dir())
    assert len(folders) >= 5
    for folder in folders:
        text = (folder / "README.md").read_text()
        assert text == cards.card(folder.name, folder, results), folder.name
        for stem, _, _ in cards._agents(folder):
            assert (folder / f"{stem}.mp4").stat().st_size > 10_000          # its replay video
            assert f"`{stem}`" in text and "not evaluated" not in text


def test_the_readmes_task_table_is_regenerated_exactly():
    """Every number of the README's task table comes from results/comparison.csv and the agents'
    metadata: the table in the README is what python -m baselines.cards writes."""
    results = cards._results(cards.RESULTS)
    text = cards.README.read_text()
    assert text == cards.readme_with_table(text, cards.task_table(results))


@pytest.mark.bad_input(
    "an agent's `seed<k>.json` that is not JSON or not training metadata, a `--results` CSV of other columns",
    "`python -m baselines.cards`",
    "one line naming the file, exit 2, no card written (JSONDecodeError and KeyError tracebacks before)",
    section="files")
def test_a_broken_agent_file_or_a_foreign_table_is_one_line(tmp_path, capsys):
    import shutil

    from baselines import cards

    folder = tmp_path / "trained" / "Viscotaxis-v0"
    folder.mkdir(parents=True)
    shutil.copyfile(cards.TRAINED / "Viscotaxis-v0" / "seed0.zip", folder / "seed0.zip")
    for text, words in (("{broken", "not JSON"), ("[]", "expected a JSON object of training metadata")):
        (folder / "seed0.json").write_text(text)
        assert cards.main(["--trained", str(tmp_path / "trained"), "--env", "Viscotaxis-v0"]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "seed0.json" in err and words in err, err
        assert not (folder / "README.md").exists()
    (tmp_path / "foreign.csv").write_text("a,b\n1,2\n")
    assert cards.main(["--results", str(tmp_path / "foreign.csv"), "--trained", str(tmp_path / "trained")]) == 2
    assert "not a comparison table" in capsys.readouterr().err
