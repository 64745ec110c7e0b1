"""Tests of ``pamleg explore``: the API, the command, the page in Chromium."""
