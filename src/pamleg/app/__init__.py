"""What both front ends of pamleg share: the command table, flags, errors and JSON.

The command line (:mod:`pamleg.cli`) and the server of ``pamleg explore``
(:mod:`pamleg.server`) each import this package, never each other: the
command line hands the server its command table
(:class:`pamleg.app.commands.CommandSet`).

- :mod:`pamleg.app.commands`: a command module's registry
  (:class:`~pamleg.app.commands.CommandTable`) and the table of every
  command, which builds each command's parser.
- :mod:`pamleg.app.lines`: one-line messages and argparse with pamleg's errors.
- :mod:`pamleg.app.args`: flag types and what the shared flags mean (``--leg``,
  the posture).
- :mod:`pamleg.app.jsonout`: results made JSON-ready as ``--json`` prints them.

Importing this package loads none of them (``pamleg --help`` stays fast).
"""
