// A delete that asks first: `open` shows the `box`, whose `no` hides it again (focus back on
// `open`) and whose `yes` runs onYes.
export function confirmFirst(open, box, no, yes, onYes) {
  open.addEventListener("click", () => {
    box.hidden = false;
    no.focus();
  });
  no.addEventListener("click", () => {
    box.hidden = true;
    open.focus();
  });
  yes.addEventListener("click", onYes);
}
