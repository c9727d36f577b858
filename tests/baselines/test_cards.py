"""The agent cards shipped beside the trained agents are what ``python -m baselines.cards`` makes
from the recorded training metadata and the reference table: no card is stale or typed by hand."""
from __future__ import annotations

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
