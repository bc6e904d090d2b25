// The page ships plotly.js, the figures' data and its own script gzip-compressed (base64 in
// <script type="application/gzip;base64"> elements). Inflate them with the browser's own
// DecompressionStream (no network: a Blob's stream, never a fetch), then run plotly.js and the page's script.
(function () {
  function bytes(text) {
    var s = atob(text.trim()), out = new Uint8Array(s.length);
    for (var i = 0; i < s.length; i++) { out[i] = s.charCodeAt(i); }
    return out;
  }
  function inflate(el) {
    var stream = new Blob([bytes(el.textContent)]).stream().pipeThrough(new DecompressionStream("gzip"));
    return new Response(stream).text();
  }
  var packed = Array.prototype.slice.call(document.querySelectorAll('script[type="application/gzip;base64"]'));
  Promise.all(packed.map(function (el) { return inflate(el).then(function (text) { return [el, text]; }); }))
    .then(function (done) {
      var code = {};
      done.forEach(function (pair) {
        var el = pair[0], text = pair[1];
        if (el.hasAttribute("data-code")) { code[el.id] = text; el.textContent = ""; return; }
        el.setAttribute("type", "application/json");  // the figures' data, as the page's script reads it
        el.textContent = text;
      });
      (0, eval)(code["plotly-js"]);  // global scope: defines window.Plotly
      (0, eval)(code["report-js"]);
    })
    .catch(function (e) {
      if (window.__errors) { window.__errors.push(String(e)); }
      document.body.setAttribute("data-error", String(e));
      throw e;
    });
})();
