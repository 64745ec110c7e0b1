"""Leg file <-> model: reading TOML tables with checked keys, the muscle tables.

Layer order (``docs/architecture.md``): ``errors`` and ``model`` hold data,
``forcelaw`` and ``geometry`` compute on it, ``io`` reads leg files and uses
``geometry`` to check a muscle can reach its attachments; nothing here is
imported by the layers below it.
"""
