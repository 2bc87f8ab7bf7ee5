"""Blender's prints held back or moved: what C code writes to file descriptors 1 and 2 is
captured (its last line for an error message) and the descriptors restored; stdout can be
sent to stderr for the duration."""

import os

from addon.core.console import Captured, captured_output, stdout_to_stderr


def test_both_descriptors_are_captured_and_restored(capfd):
    with captured_output() as captured:
        os.write(1, b"Read blend: scene.blend\n")
        os.write(2, b"Error: cannot open\n\n")
    assert captured.text == "Read blend: scene.blend\nError: cannot open\n\n"
    assert captured.last_line == "Error: cannot open"
    os.write(1, b"after\n")
    out, err = capfd.readouterr()
    assert out == "after\n" and err == ""


def test_the_last_line_of_nothing_is_empty():
    assert Captured().last_line == ""
    quiet = Captured()
    quiet.text = "  \n\n"
    assert quiet.last_line == ""


def test_stdout_goes_to_stderr_for_the_duration(capfd):
    with stdout_to_stderr():
        os.write(1, b"Saved: x.blend\n")
    os.write(1, b"{}\n")
    out, err = capfd.readouterr()
    assert out == "{}\n" and err == "Saved: x.blend\n"
