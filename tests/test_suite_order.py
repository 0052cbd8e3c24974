"""The suite's file order (tests/conftest.py): the longest files named there exist and come
first in the collection, each file's tests kept together in their own order."""

from pathlib import Path

from conftest import LONGEST_FILES


def test_the_longest_files_exist_and_are_collected_first(request):
    here = Path(__file__).parent
    missing = [name for name in LONGEST_FILES if not (here / name).is_file()]
    assert not missing, f"LONGEST_FILES names files that are gone: {missing}"
    files = []
    for item in request.session.items:
        if not files or files[-1] != item.path.name:
            files.append(item.path.name)
    assert len(files) == len(set(files)), "a file's tests were split up"
    collected = [name for name in LONGEST_FILES if name in files]
    assert files[: len(collected)] == collected
