"""Configurations: the schema of every key, its checks, configuration paths, the
:class:`~flexaero_sym.config.configuration.Config` value, loading, and the shipped TOML files
(``shipped/``).

Imports the bottom layer and :mod:`flexaero_sym.environment`; never the model.
"""
