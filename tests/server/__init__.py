"""Tests of ``pamleg explore`` (issue 13): the API, the command, the page in Chromium."""
