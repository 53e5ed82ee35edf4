"""Helpers every stage may use: the errors the command line maps to exit statuses, atomic writes and
guarded output folders, bounded input reads, signal handling, BLAS threading, progress lines, where
the package data is, and version strings. Takes paths, bytes and callables; gives files, errors and
facts about the installation. May import no other jetshape package: only the standard library
(and numpy and scipy in blas).
"""
