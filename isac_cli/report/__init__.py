"""Reading the stored results: gathering the runs' metric rows, rendering the numbers files (jinja2), the
figure and claims engines, the HTML report and the comparison with a reference set. It computes no
node: everything it reads was stored, and verified, by the stage graph (:mod:`isac_cli.campaign`)."""
