// pyafx view: the page's entry. With WebGL2 the client draws the scene itself
// (viewer.js); without it, fallback.js shows frames the server renders with the CPU
// renderer (PNG over the same token-protected API), with orbit and time.
const probe = document.createElement('canvas');
if (probe.getContext('webgl2')) {
  await import('./viewer.js');
} else {
  await import('./fallback.js');
}
