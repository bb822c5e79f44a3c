"""The `trisar` command line: one module per subcommand, each with add_parser(sub) and run(args).

Subcommand modules are found by walking this package, so adding one needs no edit elsewhere. Heavy
imports stay inside each module's run(), so `trisar --help` is instant.
"""
