"""The planted mistakes of ``python -m tests.mutation`` still apply to the code: each one's text is
in its file (a mutation whose text drifted away would stop the mutation run, or worse, test nothing)."""
from pathlib import Path

import pytest

from tests.mutation import MUTATIONS, ROOT


@pytest.mark.parametrize("mutation", MUTATIONS, ids=[m.name for m in MUTATIONS])
def test_every_mutation_finds_its_text(mutation):
    source = (ROOT / mutation.path).read_text()
    assert mutation.old in source
    assert mutation.new != mutation.old
    for area in mutation.tests:
        assert (Path(ROOT) / area).exists()
