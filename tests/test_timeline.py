"""The step-through cursor: forward, back, seek, play, jump by kind."""

from lessons.loader import find_lesson
from lessons.runner import run_lesson
from raycaster.events import EventKind
from viz.viewer.timeline import Player


def _player(key_only: bool = True) -> Player:
    return Player(run_lesson(find_lesson("bsp-example-3")).queries[0].trace, key_only=key_only)


def test_steps_follow_the_key_narration() -> None:
    player = _player()
    trace = player.trace
    seen = [player.event.narration]
    while player.next():
        seen.append(player.event.narration)
    assert seen == [trace.events[0].narration] + trace.key_narration   # step 0: the setup frame
    assert player.position == (11, 11) and not player.next()
    player.back()
    assert player.event.narration == trace.key_narration[-2]
    player.first()
    assert player.position == (0, 11) and not player.back()


def test_all_steps_mode_visits_every_event() -> None:
    player = _player(key_only=False)
    count = 1
    while player.next():
        count += 1
    assert count == len(player.trace.events)


def test_seek_clamps_and_play_advances() -> None:
    player = _player()
    player.seek(99)
    assert player.position == (11, 11)
    player.toggle()  # at the end: starts over, at the setup frame
    assert player.playing and player.position == (0, 11)
    player.speed = 2.0
    assert player.tick(1.0) and player.position == (2, 11)
    player.tick(100.0)
    assert not player.playing and player.position == (11, 11)


def test_jump_to_the_next_primitive_test() -> None:
    player = _player()
    assert player.next_of(EventKind.PRIM_TEST)
    assert player.event.kind is EventKind.PRIM_TEST
    player.last()
    assert not player.next_of(EventKind.PRIM_TEST)
