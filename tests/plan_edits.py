"""Edits of a plan file's JSON data, shared by the tests that hand the CLI an edited plan."""

from __future__ import annotations


def set_at(keys: tuple, value):
    """An edit that sets ``data[keys[0]][keys[1]]...`` to ``value`` in place."""
    def edit(data):
        node = data
        for key in keys[:-1]:
            node = node[key]
        node[keys[-1]] = value
    return edit
