"""Campaign manifests, expansion into runs, execution and the artifact store."""
